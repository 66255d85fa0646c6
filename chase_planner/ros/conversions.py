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
Messages <-> core values: poses, paths, obstacle polygons, status, diagnostics, markers.

Every input is checked here before any geometry touches it (docs/design.md section 6: a NaN point
looks free to shapely). A message that cannot be used raises :class:`BadInput` naming why.
"""

import math
import struct
from typing import Any, Iterable, List, Mapping, Optional, Sequence, Tuple

from builtin_interfaces.msg import Time
from chase_planner.core.geometry import MAX_COORDINATE, Point, shown
from chase_planner.core.obstacles import ObstacleError, ObstacleStore
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (Point as PointMsg, Point32, PolygonInstanceStamped, Pose,
                               PoseStamped, Quaternion)
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.serialization import deserialize_message
from rclpy.time import Time as RosTime
from shapely.geometry import Polygon
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

#: a quaternion shorter than this is "zero" (no orientation at all)
MIN_QUATERNION_NORM = 1e-6


class BadInput(ValueError):
    """
    A message the nodes drop; ``kind`` says which counter it goes to.

    :param kind: ``nonfinite``, ``range``, ``quaternion``, ``frame`` or ``obstacle``
    :param message: one line for the log
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


def _frame(name: str) -> str:
    return shown(name) if name else "'' (empty)"


def check_frame(frame_id: str, expected: str, what: str) -> None:
    """
    Raise :class:`BadInput` unless ``frame_id`` is ``expected``.

    :param frame_id: the message's frame
    :param expected: the node's ``frame_id``
    :param what: what the message is, for the log line
    """
    if frame_id != expected:
        raise BadInput('frame', f'{what} in frame {_frame(frame_id)} dropped: expected frame '
                       f'{_frame(expected)}')


# --- poses -----------------------------------------------------------------------------------

def yaw_to_quaternion(yaw: float) -> Quaternion:
    """
    Return the quaternion of a rotation by ``yaw`` about z.

    :param yaw: heading, radians, counter-clockwise from x
    """
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def quaternion_to_yaw(q: Quaternion) -> float:
    """Return the heading about z of a quaternion (need not be normalized)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def point_from_pose(msg: PoseStamped, frame_id: str, what: str = 'pose') -> Point:
    """
    Return the (x, y) of a stamped pose after checking it.

    :param msg: the pose
    :param frame_id: the frame it must be in
    :param what: what the pose is, for the log line
    :return: the position
    :raises BadInput: another frame, a non-finite value, a position outside the core's working
        range (``|x|, |y| <= MAX_COORDINATE``, kind ``range``) or a zero quaternion
    """
    check_frame(msg.header.frame_id, frame_id, what)
    p, q = msg.pose.position, msg.pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        raise BadInput('nonfinite', f'{what} with a non-finite value dropped: position '
                       f'({p.x}, {p.y}, {p.z}), orientation ({q.x}, {q.y}, {q.z}, {q.w})')
    if abs(p.x) > MAX_COORDINATE or abs(p.y) > MAX_COORDINATE:
        raise BadInput('range', f'{what} outside the working range |x|, |y| <= '
                       f'{MAX_COORDINATE:g} m dropped: position ({p.x!r}, {p.y!r})')
    if math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w) < MIN_QUATERNION_NORM:
        raise BadInput('quaternion', f'{what} with a zero quaternion dropped')
    return (float(p.x), float(p.y))


#: the frame of a body-frame ``cmd_vel`` (REP 105's base_link, as Nav2's robot_base_frame)
BASE_FRAME = 'base_link'


def odometry_pose(msg: Odometry, frame_id: str, what: str = 'odometry'
                  ) -> Tuple[float, float, float, float, float]:
    """
    Return (x, y, yaw, v, w) of an odometry message in its own frame after checking it.

    v is the twist's linear x and w its angular z (the child frame's, the body's).

    :param msg: the odometry
    :param frame_id: the frame it must be in (``odom_frame``)
    :param what: what the message is, for the log line
    :raises BadInput: as :func:`point_from_pose` (another frame, non-finite, out of range, zero
        quaternion), and a non-finite twist (kind ``nonfinite``)
    """
    pose_msg = PoseStamped(header=msg.header, pose=msg.pose.pose)
    x, y = point_from_pose(pose_msg, frame_id, what)
    t = msg.twist.twist
    twist = (t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z)
    if not all(math.isfinite(v) for v in twist):
        raise BadInput('nonfinite', f'{what} with a non-finite twist dropped: {twist}')
    return (x, y, quaternion_to_yaw(msg.pose.pose.orientation), float(t.linear.x),
            float(t.angular.z))


def odometry_checked(msg: Odometry, frame_id: str, now: Any, timeout: float
                     ) -> Tuple[float, float, float, float, float, Any]:
    """
    Return (x, y, yaw, v, w, stamp) of odometry checked as the planner and the fleet take it.

    :func:`odometry_pose`, and a stamp more than ``timeout`` ahead of ``now`` is refused.

    :param msg: the odometry
    :param frame_id: the frame it must be in (``odom_frame``)
    :param now: the node clock's ``rclpy.time.Time`` (its clock type is the stamp's)
    :param timeout: s, ``odom_timeout``
    :raises BadInput: as :func:`odometry_pose`, and kind ``future``
    """
    x, y, yaw, v, w = odometry_pose(msg, frame_id)
    stamp = RosTime.from_msg(msg.header.stamp, clock_type=now.clock_type)
    ahead = (stamp - now).nanoseconds * 1e-9
    if ahead > timeout:
        raise BadInput('future', f'odometry stamped {ahead:.3f} s in the future '
                       f'(more than odom_timeout {timeout:g} s) dropped')
    return x, y, yaw, v, w, stamp


def fill_twist(msg: Any, v: float, vy: float, w: float) -> Any:
    """
    Fill a Twist (or a TwistStamped's twist) with a planar command and return the message.

    :param msg: geometry_msgs Twist or TwistStamped
    :param v: linear.x, m/s
    :param vy: linear.y, m/s
    :param w: angular.z, rad/s
    """
    twist = msg.twist if hasattr(msg, 'twist') else msg
    twist.linear.x, twist.linear.y, twist.linear.z = float(v), float(vy), 0.0
    twist.angular.x, twist.angular.y, twist.angular.z = 0.0, 0.0, float(w)
    return msg


def pose(point: Sequence[float], yaw: float) -> Pose:
    """Return a Pose at ``point`` (z = 0) heading ``yaw``."""
    return Pose(position=PointMsg(x=float(point[0]), y=float(point[1]), z=0.0),
                orientation=yaw_to_quaternion(yaw))


def fill_pose_stamped(msg: PoseStamped, point: Sequence[float], yaw: float, frame_id: str,
                      stamp: Time) -> PoseStamped:
    """
    Set a PoseStamped in place to ``point`` heading ``yaw`` (z, roll and pitch zero).

    :param msg: the message to overwrite (a publisher serializes at ``publish``, so one
        message object can be reused every tick)
    :param point: position
    :param yaw: heading, radians
    :param frame_id: frame
    :param stamp: time stamp
    :return: ``msg``
    """
    header = msg.header
    header.frame_id = frame_id
    header.stamp = stamp
    pos = msg.pose.position
    pos.x = float(point[0])
    pos.y = float(point[1])
    pos.z = 0.0
    q = msg.pose.orientation
    q.x = 0.0
    q.y = 0.0
    q.z = math.sin(0.5 * yaw)
    q.w = math.cos(0.5 * yaw)
    return msg


def pose_stamped(point: Sequence[float], yaw: float, frame_id: str, stamp: Time
                 ) -> PoseStamped:
    """
    Return a new PoseStamped at ``point`` heading ``yaw``.

    :param point: position
    :param yaw: heading, radians
    :param frame_id: frame
    :param stamp: time stamp
    """
    return fill_pose_stamped(PoseStamped(), point, yaw, frame_id, stamp)


def heading(points: Sequence[Sequence[float]], default: float) -> float:
    """
    Return the direction of the last non-zero segment of a polyline, else ``default``.

    :param points: the polyline
    :param default: heading when the polyline does not move
    """
    for i in range(len(points) - 1, 0, -1):
        dx = points[i][0] - points[i - 1][0]
        dy = points[i][1] - points[i - 1][1]
        if dx != 0.0 or dy != 0.0:
            return math.atan2(dy, dx)
    return default


def path_msg(points: Sequence[Sequence[float]], frame_id: str, stamp: Time,
             yaw: float = 0.0) -> Path:
    """
    Return a nav_msgs/Path through ``points``, each pose heading along its segment.

    :param points: the polyline
    :param frame_id: frame
    :param stamp: time stamp of the path and of every pose
    :param yaw: heading of a single point or of the poses of zero-length segments
    """
    return PathWriter().write(points, frame_id, stamp, yaw)


class PathWriter:
    """Writes paths into one reused Path message and a pool of poses (cheap every tick)."""

    def __init__(self) -> None:
        self.msg = Path()
        self._pool: List[PoseStamped] = []

    def write(self, points: Sequence[Sequence[float]], frame_id: str, stamp: Time,
              yaw: float = 0.0) -> Path:
        """Return the message set to the path through ``points`` (see :func:`path_msg`)."""
        n = len(points)
        while len(self._pool) < n:
            self._pool.append(PoseStamped())
        for i in range(n):
            if i + 1 < n:
                yaw = heading(points[i:i + 2], yaw)
            fill_pose_stamped(self._pool[i], points[i], yaw, frame_id, stamp)
        msg = self.msg
        msg.header.frame_id = frame_id
        msg.header.stamp = stamp
        msg.poses = self._pool[:n]
        return msg


# --- obstacles -------------------------------------------------------------------------------

def obstacle_points(msg: PolygonInstanceStamped, frame_id: str
                    ) -> Tuple[int, List[Tuple[float, float]]]:
    """
    Return ``(id, vertices)`` of one obstacle message (no vertices: remove the id).

    The vertices are checked later, by :func:`chase_planner.core.obstacles.polygons_from_rings`.

    :raises BadInput: the message is in another frame
    """
    oid = int(msg.polygon.id)
    check_frame(msg.header.frame_id, frame_id, f'obstacle {oid}')
    return oid, [(p.x, p.y) for p in msg.polygon.polygon.points]


def _aligned(pos: int, n: int) -> int:
    """Return ``pos`` (counted from the CDR payload's start, after its 4-byte header) aligned."""
    return pos + (-(pos - 4)) % n


def obstacle_points_from_cdr(data: bytes, frame_id: str) -> Tuple[int, Sequence[Any]]:
    """
    Return ``(id, vertices)`` of a serialized PolygonInstanceStamped (raw subscription).

    rclpy turns each of a big polygon's points into a Python message object, about 2.5 us a
    point on the executor's thread (a quarter of a 10 Hz period for 100,000 points); this reads
    the little-endian CDR layout of the message (header stamp, frame_id, the Point32 sequence,
    the int64 id) with numpy instead. Anything unexpected falls back to rclpy's own
    deserialization, so the result is the message's either way. The vertices come as an
    ``(n, 2)`` float array (the World builder turns them into a list on its own thread).

    :raises BadInput: the message is in another frame
    """
    try:
        buf = memoryview(data)
        if bytes(buf[:2]) != b'\x00\x01':          # CDR little endian
            raise ValueError('not little-endian CDR')
        (slen,) = struct.unpack_from('<I', buf, 12)
        frame = bytes(buf[16:16 + slen - 1]).decode('utf-8')
        pos = _aligned(16 + slen, 4)
        (n,) = struct.unpack_from('<I', buf, pos)
        xyz = np.frombuffer(buf, dtype='<f4', count=3 * n, offset=pos + 4)
        pos = _aligned(pos + 4 + 12 * n, 8)
        (oid,) = struct.unpack_from('<q', buf, pos)
        if pos + 8 != len(buf) and len(buf) - (pos + 8) >= 8:
            raise ValueError('trailing bytes')
    except (ValueError, struct.error, UnicodeDecodeError):
        msg = deserialize_message(bytes(data), PolygonInstanceStamped)
        return obstacle_points(msg, frame_id)
    check_frame(frame, frame_id, f'obstacle {oid}')
    return int(oid), xyz.reshape(n, 3)[:, :2].astype(np.float64)   # an (n, 2) array


def apply_obstacle(store: ObstacleStore, msg: PolygonInstanceStamped, frame_id: str
                   ) -> Optional[str]:
    """
    Upsert or remove the obstacle of one message in ``store``.

    :param store: the node's obstacle set
    :param msg: the message
    :param frame_id: the frame it must be in
    :return: a log line when the polygon was repaired, else None
    :raises BadInput: the message was rejected (the set is unchanged)
    """
    oid, points = obstacle_points(msg, frame_id)
    try:
        return store.apply(oid, points)
    except ObstacleError as exc:
        raise BadInput('obstacle', str(exc)) from None


def obstacle_msg(oid: int, polygon: Optional[Polygon], frame_id: str, stamp: Time
                 ) -> PolygonInstanceStamped:
    """
    Return the message of one hole-free obstacle, or of its removal (``polygon`` None).

    :param oid: the obstacle id
    :param polygon: a polygon without holes (its exterior ring is sent, unclosed)
    :param frame_id: frame
    :param stamp: time stamp
    """
    msg = PolygonInstanceStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.polygon.id = int(oid)
    if polygon is not None:
        if polygon.interiors:
            raise ValueError(f'obstacle {oid} has holes; split it first (split_holes)')
        coords = list(polygon.exterior.coords)[:-1]
        msg.polygon.polygon.points = [Point32(x=float(x), y=float(y), z=0.0)
                                      for x, y in coords]
    return msg


# --- status, diagnostics, markers ------------------------------------------------------------

def status_msg(word: str) -> String:
    """Return the chase/status message of one status word."""
    return String(data=str(word))


def diagnostics_msg(name: str, level: bytes, message: str, values: Mapping[str, object],
                    stamp: Time, hardware_id: str = '') -> DiagnosticArray:
    """
    Return a DiagnosticArray with one status.

    :param name: status name (the node's fully qualified name)
    :param level: ``DiagnosticStatus.OK``, ``WARN`` or ``ERROR`` (bytes)
    :param message: one line
    :param values: key -> value (formatted with ``str``; bools as true/false)
    :param stamp: time stamp
    :param hardware_id: hardware id
    """
    def text(v: object) -> str:
        if isinstance(v, bool):
            return 'true' if v else 'false'
        if isinstance(v, float):
            return f'{v:.6g}'
        return str(v)

    status = DiagnosticStatus(level=level, name=name, message=message,
                              hardware_id=hardware_id,
                              values=[KeyValue(key=k, value=text(v)) for k, v in values.items()])
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = stamp
    return msg


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def new_marker(ns: int, kind: int, frame_id: str, stamp: Time, name: str) -> Marker:
    """Return an ADD marker of ``kind``, id ``ns`` in namespace ``name``, identity pose."""
    m = Marker()
    m.header.frame_id = frame_id
    m.header.stamp = stamp
    m.ns = name
    m.id = ns
    m.type = kind
    m.action = Marker.ADD
    m.pose.orientation.w = 1.0
    return m


def _line_list(polygons: Iterable[Polygon]) -> List[PointMsg]:
    pts: List[PointMsg] = []
    for poly in polygons:
        for ring in (poly.exterior, *poly.interiors):
            c = list(ring.coords)
            for a, b in zip(c, c[1:]):
                pts.append(PointMsg(x=float(a[0]), y=float(a[1]), z=0.0))
                pts.append(PointMsg(x=float(b[0]), y=float(b[1]), z=0.0))
    return pts


def markers_msg(frame_id: str, stamp: Time, obstacles: Optional[Sequence[Polygon]],
                chaser: Optional[Sequence[float]], target: Optional[Sequence[float]],
                chaser_trail: Sequence[Sequence[float]], target_trail: Sequence[Sequence[float]],
                capture_radius: float = 0.3) -> MarkerArray:
    """
    Return the RViz / Foxglove markers: obstacles, target, chaser and their trails.

    :param frame_id: frame
    :param stamp: time stamp
    :param obstacles: the obstacles as planned around (None: leave the obstacle marker as is)
    :param chaser: chaser position (None: not shown)
    :param target: target position (None: not shown)
    :param chaser_trail: recent chaser positions
    :param target_trail: recent target positions
    :param capture_radius: the capture disc drawn around the target
    """
    out = MarkerArray()
    if obstacles is not None:
        m = new_marker(0, Marker.LINE_LIST, frame_id, stamp, 'obstacles')
        m.scale.x = 0.05
        m.color = _color(0.8, 0.2, 0.2)
        m.points = _line_list(obstacles)
        if not m.points:
            m.action = Marker.DELETE
        out.markers.append(m)
    for ns, p, color in (('chaser', chaser, _color(0.1, 0.4, 1.0)),
                         ('target', target, _color(1.0, 0.6, 0.0))):
        m = new_marker(0, Marker.SPHERE, frame_id, stamp, ns)
        if p is None:
            m.action = Marker.DELETE
        else:
            m.pose.position = PointMsg(x=float(p[0]), y=float(p[1]), z=0.0)
            size = max(2.0 * capture_radius, 0.1) if ns == 'target' else 0.3
            m.scale.x = m.scale.y = m.scale.z = size
            m.color = color
            if ns == 'target':
                m.color.a = 0.6
        out.markers.append(m)
    for i, (trail, color) in enumerate(((chaser_trail, _color(0.1, 0.4, 1.0, 0.8)),
                                        (target_trail, _color(1.0, 0.6, 0.0, 0.8)))):
        m = new_marker(i, Marker.LINE_STRIP, frame_id, stamp, 'trails')
        m.scale.x = 0.03
        m.color = color
        m.points = [PointMsg(x=float(p[0]), y=float(p[1]), z=0.0) for p in trail]
        if len(m.points) < 2:
            m.action = Marker.DELETE
            m.points = []
        out.markers.append(m)
    return out
