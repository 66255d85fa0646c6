# Copyright 2026 chase_planner developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""
The viewers' obstacle markers: filled and outlined, latched (docs/design.md section 15).

``chase/obstacle_markers`` (visualization_msgs/MarkerArray, reliable, transient local, depth
1) carries the obstacles as the planner plans around them: per obstacle ``i`` a
``TRIANGLE_LIST`` marker (namespace ``obstacle_fills``, id ``i``) from the constrained
triangulation of :func:`chase_planner.core.triangles.triangulate` (holes left empty), and a
``LINE_LIST`` outline (namespace ``obstacle_outlines``, id ``i``), after one ``DELETEALL``
that clears the obstacles of the previous message. Being latched, a viewer that joins late
gets the current set at once. A big polygon takes a while to cut and convert, so
:class:`ObstacleMarkerPublisher` builds and publishes on a worker thread, off the tick path.
"""

import threading
import time
from typing import Optional, Sequence, Tuple

from builtin_interfaces.msg import Time
from chase_planner.core.triangles import triangulate
from chase_planner.ros import conversions as conv
from chase_planner.ros.tick_window import Durations
from geometry_msgs.msg import Point as PointMsg
from shapely.geometry import Polygon
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

__all__ = ['FILL_NS', 'OUTLINE_NS', 'ObstacleMarkerPublisher', 'obstacle_markers_msg',
           'status_marker', 'STATUS_NS']

#: marker namespaces of ``chase/obstacle_markers`` and of the status text in ``chase/markers``
FILL_NS = 'obstacle_fills'
OUTLINE_NS = 'obstacle_outlines'
STATUS_NS = 'status'
#: fills lie this far below the map plane, so outlines, trails and poses draw over them
FILL_Z = -0.01
FILL_COLOR = (0.8, 0.2, 0.2, 0.35)
OUTLINE_COLOR = (0.8, 0.2, 0.2, 1.0)
#: points converted between two yields of the GIL, so the worker thread never holds it long
#: against the node's tick (a few milliseconds of Python at a time)
YIELD_EVERY = 2048


def _marker(kind: int, ns: str, mid: int, frame_id: str, stamp: Time,
            rgba: Tuple[float, float, float, float]) -> Marker:
    m = conv.new_marker(mid, kind, frame_id, stamp, ns)
    m.color = ColorRGBA(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])
    return m


def _points(xy) -> list:
    out: list = []
    for k, (x, y) in enumerate(xy):
        if k % YIELD_EVERY == YIELD_EVERY - 1:
            time.sleep(0)   # lets a waiting thread (the executor's) take the GIL
        out.append(PointMsg(x=float(x), y=float(y), z=0.0))
    return out


def fill_marker(polygon: Polygon, mid: int, frame_id: str, stamp: Time) -> Marker:
    """
    Return the ``TRIANGLE_LIST`` marker that fills one obstacle (holes left empty).

    :param polygon: the obstacle, a valid polygon
    :param mid: marker id (the obstacle's index)
    :param frame_id: frame
    :param stamp: time stamp
    """
    m = _marker(Marker.TRIANGLE_LIST, FILL_NS, mid, frame_id, stamp, FILL_COLOR)
    m.scale.x = m.scale.y = m.scale.z = 1.0   # a triangle list is scaled by it
    m.pose.position.z = FILL_Z
    m.points = _points(triangulate(polygon).reshape(-1, 2))
    return m


def outline_marker(polygon: Polygon, mid: int, frame_id: str, stamp: Time) -> Marker:
    """
    Return the ``LINE_LIST`` marker of one obstacle's rings (outer ring and holes).

    :param polygon: the obstacle
    :param mid: marker id (the obstacle's index)
    :param frame_id: frame
    :param stamp: time stamp
    """
    m = _marker(Marker.LINE_LIST, OUTLINE_NS, mid, frame_id, stamp, OUTLINE_COLOR)
    m.scale.x = 0.05
    pts = []
    for ring in (polygon.exterior, *polygon.interiors):
        c = list(ring.coords)
        for a, b in zip(c, c[1:]):
            pts.append(a[:2])
            pts.append(b[:2])
    m.points = _points(pts)
    return m


def obstacle_markers_msg(frame_id: str, stamp: Time,
                         obstacles: Sequence[Polygon]) -> MarkerArray:
    """
    Return the ``chase/obstacle_markers`` message: DELETEALL, then fill and outline per obstacle.

    :param frame_id: frame
    :param stamp: time stamp
    :param obstacles: the obstacles (valid polygons, holes allowed)
    """
    clear = Marker()
    clear.header.frame_id = frame_id
    clear.header.stamp = stamp
    clear.action = Marker.DELETEALL
    out = MarkerArray(markers=[clear])
    for i, poly in enumerate(obstacles):
        out.markers.append(fill_marker(poly, i, frame_id, stamp))
        out.markers.append(outline_marker(poly, i, frame_id, stamp))
    return out


def status_marker(frame_id: str, stamp: Time, at: Optional[Sequence[float]],
                  text: str) -> Marker:
    """
    Return the status text shown above the chaser (``TEXT_VIEW_FACING``, namespace ``status``).

    :param frame_id: frame
    :param stamp: time stamp
    :param at: the chaser's position (None: the text is deleted)
    :param text: e.g. ``CHASING  3.20 m``
    """
    m = _marker(Marker.TEXT_VIEW_FACING, STATUS_NS, 0, frame_id, stamp, (1.0, 1.0, 1.0, 1.0))
    if at is None:
        m.action = Marker.DELETE
        return m
    m.pose.position = PointMsg(x=float(at[0]), y=float(at[1]) + 0.6, z=0.5)
    m.scale.z = 0.4   # the height of a capital letter
    m.text = text
    return m


class ObstacleMarkerPublisher:
    """
    Publish ``chase/obstacle_markers`` for each new obstacle set, built on a worker thread.

    Only the newest set waiting is built: a set replaced before its turn is skipped.

    :param publisher: an rclpy publisher of MarkerArray (latched profile)
    :param clock: returns the stamp (a ``builtin_interfaces/Time``)
    :param on_error: called with the exception when a build fails (the worker goes on)
    :param window: the node's tick window: a build starts only between ticks (None: at once;
        docs/design.md section 25)
    """

    def __init__(self, publisher, clock, on_error=None, window=None) -> None:
        self._window = window
        self._took = Durations()
        self._pub = publisher
        self._clock = clock
        self._on_error = on_error or (lambda exc: None)
        self._cv = threading.Condition()
        self._pending: Optional[Tuple[str, Tuple[Polygon, ...]]] = None
        self._busy = False
        self._stop = False
        self.published = 0
        self._thread = threading.Thread(target=self._run, name='obstacle_markers',
                                        daemon=True)
        self._thread.start()

    def show(self, frame_id: str, obstacles: Sequence[Polygon]) -> None:
        """Publish this obstacle set (replacing any set not yet built)."""
        with self._cv:
            self._pending = (frame_id, tuple(obstacles))
            if self._window is None:
                self._cv.notify()
            # else the worker looks in the next gap between ticks: woken now, it would take
            # the GIL inside the tick that calls this

    @property
    def idle(self) -> bool:
        """Return True when nothing is waiting or being built."""
        with self._cv:
            return self._pending is None and not self._busy

    def close(self) -> None:
        """Stop the worker (a set not yet built is dropped)."""
        with self._cv:
            self._stop = True
            self._cv.notify()
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while True:
            with self._cv:
                while self._pending is None and not self._stop:
                    self._cv.wait(None if self._window is None else self._window.next_gap())
                if self._stop:
                    return
                self._busy = True
            held = False
            if self._window is not None:        # a set that comes meanwhile replaces it
                held = self._window.wait(self._took.expected, lambda: self._stop)
            with self._cv:
                (frame_id, obstacles), self._pending = self._pending, None
            t0 = time.perf_counter()
            try:
                try:
                    msg = obstacle_markers_msg(frame_id, self._clock(), obstacles)
                    self._pub.publish(msg)
                finally:
                    if self._window is not None:
                        self._window.release(held)
                self._took.add(time.perf_counter() - t0)
                self.published += 1
            except Exception as exc:  # noqa: B902  (the worker must survive anything)
                self._on_error(exc)
            finally:
                with self._cv:
                    self._busy = False
