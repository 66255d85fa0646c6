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
A chase served live to Foxglove without a ROS graph, and written to MCAP.

docs/design.md section 15 describes the live view.

:class:`LiveView` starts a Foxglove WebSocket server (the ``foxglove.websocket.v1`` protocol of
the Foxglove SDK) on localhost and, optionally, an MCAP writer on the same channels. Its
channels carry the names of the ROS topics the planner publishes, in Foxglove's own schemas, so
``config/foxglove_layout.json`` shows a live run as it shows a ROS graph or a bag:

=========================== ============================ ===================================
channel                     schema                       what
=========================== ============================ ===================================
``/chase/obstacle_markers`` foxglove.SceneUpdate         filled obstacles (triangle lists of
                                                         :func:`~chase_planner.core.triangles
                                                         .triangulate`) and their outlines;
                                                         sent again to each new subscriber
``/chase/markers``          foxglove.SceneUpdate         chaser, target with its capture
                                                         disc, both trails, the status text
``/chaser/cmd_pose``        foxglove.PoseInFrame         the chaser after the tick
``/target/pose``            foxglove.PoseInFrame         the target sensed for the tick
``/chaser/path``            foxglove.PosesInFrame        the polyline travelled in the tick
``/chase/status``           JSON ``{data, tick}``        the status word
``/chase/distance``         JSON ``{data, tick}``        chaser to target, m
=========================== ============================ ===================================

:func:`play` paces the frames of a run in real time. No rclpy here.
"""

import argparse
from dataclasses import dataclass
import json
import math
import sys
import threading
import time
from typing import Callable, Iterable, List, Optional, Sequence, Tuple

from chase_planner.core.geometry import Point
from chase_planner.core.params import TICK_RATE
from chase_planner.core.trace import Trace
from chase_planner.core.triangles import triangulate
from chase_planner.errors import UsageError
import foxglove
from foxglove.channels import (PoseInFrameChannel, PosesInFrameChannel, SceneUpdateChannel)
from foxglove.messages import (Color, LinePrimitive, LinePrimitiveLineType, Point3, Pose,
                               PoseInFrame, PosesInFrame, Quaternion, SceneEntity, SceneUpdate,
                               SpherePrimitive, TextPrimitive, Timestamp, TriangleListPrimitive,
                               Vector3)
from shapely.geometry import Polygon

__all__ = ['add_live_arguments', 'CHANNELS', 'DEFAULT_PORT', 'frames_of_trace', 'LiveError',
           'LiveFrame', 'LiveView', 'open_live', 'play', 'serve_trace']

#: the port foxglove_bridge uses too
DEFAULT_PORT = 8765
#: the channel topics, in the order they are created
CHANNELS = ('/chase/obstacle_markers', '/chase/markers', '/chaser/cmd_pose', '/target/pose',
            '/chaser/path', '/chase/status', '/chase/distance')
#: positions kept in each trail
TRAIL_LENGTH = 2000
#: after the first subscription, the client has this long for its others before the run goes
SETTLE = 0.5


def _json_schema(name: str, data_type: str) -> foxglove.Schema:
    schema = {'type': 'object', 'properties': {'data': {'type': data_type},
                                               'tick': {'type': 'integer'}}}
    return foxglove.Schema(name=name, encoding='jsonschema', data=json.dumps(schema).encode())


class LiveError(Exception):
    """The server or the MCAP file cannot be started (port taken, file exists): one line."""


@dataclass(frozen=True)
class LiveFrame:
    """
    One tick as the viewers see it.

    :param tick: tick number (0: the start)
    :param chaser: chaser position after the tick
    :param target: target sensed for the tick (None: none)
    :param status: the status word
    :param moved: the polyline travelled in the tick, from the previous position
    """

    tick: int
    chaser: Point
    target: Optional[Point]
    status: str
    moved: Tuple[Point, ...]


def _rgba(r: float, g: float, b: float, a: float = 1.0) -> Color:
    return Color(r=r, g=g, b=b, a=a)


def _p3(p: Sequence[float], z: float = 0.0) -> Point3:
    return Point3(x=float(p[0]), y=float(p[1]), z=z)


def _pose(p: Sequence[float], yaw: float = 0.0, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=float(p[0]), y=float(p[1]), z=z),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)))


def _stamp(ns: int) -> Timestamp:
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _yaw(moved: Sequence[Point], last: float) -> float:
    if len(moved) >= 2:
        (x0, y0), (x1, y1) = moved[-2], moved[-1]
        if (x0, y0) != (x1, y1):
            return math.atan2(y1 - y0, x1 - x0)
    return last


def obstacle_entities(obstacles: Sequence[Polygon], frame_id: str,
                      ns: int) -> List[SceneEntity]:
    """Return one entity per obstacle: its fill (triangle list) and its outline (line list)."""
    out = []
    stamp = _stamp(ns)
    for i, poly in enumerate(obstacles):
        tris = triangulate(poly).reshape(-1, 2)
        edges: List[Point3] = []
        for ring in (poly.exterior, *poly.interiors):
            c = list(ring.coords)
            for a, b in zip(c, c[1:]):
                edges += [_p3(a), _p3(b)]
        out.append(SceneEntity(
            timestamp=stamp, frame_id=frame_id, id=f'obstacle_{i}',
            triangles=[TriangleListPrimitive(pose=_pose((0.0, 0.0), z=-0.01),
                                             points=[_p3(p) for p in tris],
                                             color=_rgba(0.8, 0.2, 0.2, 0.35))],
            lines=[LinePrimitive(type=LinePrimitiveLineType.LineList, pose=_pose((0.0, 0.0)),
                                 thickness=0.05, points=edges,
                                 color=_rgba(0.8, 0.2, 0.2))]))
    return out


class LiveView:
    """
    Serve a chase over the Foxglove WebSocket protocol, and optionally write it to MCAP.

    :param port: TCP port on ``host`` (0: any free port; :attr:`port` tells which)
    :param host: the address to listen on (default localhost only)
    :param mcap: write the same channels to this MCAP file (it must not exist)
    :param frame_id: frame of every message
    :param capture_radius: radius of the disc drawn around the target
    :raises LiveError: the port is taken, or the MCAP file cannot be created
    """

    def __init__(self, port: int = DEFAULT_PORT, host: str = '127.0.0.1',
                 mcap: Optional[str] = None, frame_id: str = 'map',
                 capture_radius: float = 0.3) -> None:
        self._frame = frame_id
        self._radius = capture_radius
        self._ctx = foxglove.Context()
        self._subscribed = threading.Event()
        self._obstacles: Optional[SceneUpdate] = None
        self._lock = threading.Lock()
        self._trails: Tuple[List[Point], List[Point]] = ([], [])
        self._yaw = 0.0
        self._mcap = None
        self._server = None
        if mcap is not None:
            try:
                self._mcap = foxglove.open_mcap(mcap, context=self._ctx)
            except Exception as exc:  # noqa: B902  (the SDK raises its own error types)
                raise LiveError(f'cannot write MCAP file {mcap!r}: {exc}') from None
        ctx = self._ctx
        self._scene_obstacles = SceneUpdateChannel(CHANNELS[0], context=ctx)
        self._scene = SceneUpdateChannel(CHANNELS[1], context=ctx)
        self._cmd = PoseInFrameChannel(CHANNELS[2], context=ctx)
        self._target = PoseInFrameChannel(CHANNELS[3], context=ctx)
        self._path = PosesInFrameChannel(CHANNELS[4], context=ctx)
        self._status = foxglove.Channel(CHANNELS[5], schema=_json_schema(
            'chase_planner.Status', 'string'), message_encoding='json', context=ctx)
        self._distance = foxglove.Channel(CHANNELS[6], schema=_json_schema(
            'chase_planner.Distance', 'number'), message_encoding='json', context=ctx)
        try:
            self._server = foxglove.start_server(
                name='chase_planner', host=host, port=port, context=ctx,
                server_listener=_Listener(self))
        except Exception as exc:  # noqa: B902
            self._close_mcap()
            raise LiveError(f'cannot serve on {host}:{port}: {exc}') from None

    @property
    def port(self) -> int:
        """Return the TCP port the server listens on."""
        return int(self._server.port)

    @property
    def url(self) -> str:
        """Return the address a Foxglove client opens (``ws://127.0.0.1:PORT``)."""
        return f'ws://127.0.0.1:{self.port}'

    def wait_for_subscriber(self, timeout: Optional[float] = None) -> bool:
        """
        Wait until a client subscribes to a channel, then :data:`SETTLE` for its others.

        The wait goes in short steps, so Ctrl-C gets through.

        :param timeout: the longest wait for the first subscription, s (None: no limit)
        :return: True once a client has subscribed
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._subscribed.is_set():
            left = 0.1 if deadline is None else min(0.1, deadline - time.monotonic())
            if left <= 0:
                return False
            self._subscribed.wait(left)
        time.sleep(SETTLE)
        return True

    def show_obstacles(self, obstacles: Sequence[Polygon], log_time: Optional[int] = None
                       ) -> None:
        """Send the obstacles (and keep them for every client that subscribes later)."""
        ns = time.time_ns() if log_time is None else log_time
        update = SceneUpdate(entities=obstacle_entities(obstacles, self._frame, ns))
        with self._lock:
            self._obstacles = update
        self._scene_obstacles.log(update, log_time=ns)

    def _resend_obstacles(self) -> None:
        with self._lock:
            update = self._obstacles
        if update is not None:
            self._scene_obstacles.log(update)

    def show(self, frame: LiveFrame, log_time: Optional[int] = None) -> None:
        """Send one tick on every channel, all with the same log time."""
        ns = time.time_ns() if log_time is None else log_time
        stamp = _stamp(ns)
        chaser_trail, target_trail = self._trails
        if not chaser_trail or chaser_trail[-1] != frame.chaser:
            chaser_trail.append(frame.chaser)
        if frame.target is not None and (not target_trail or target_trail[-1] != frame.target):
            target_trail.append(frame.target)
        del chaser_trail[:-TRAIL_LENGTH], target_trail[:-TRAIL_LENGTH]
        self._yaw = _yaw(frame.moved, self._yaw)
        gap = None if frame.target is None else math.dist(frame.chaser, frame.target)
        self._scene.log(SceneUpdate(entities=self._entities(frame, gap, stamp)), log_time=ns)
        self._cmd.log(PoseInFrame(timestamp=stamp, frame_id=self._frame,
                                  pose=_pose(frame.chaser, self._yaw)), log_time=ns)
        if frame.target is not None:
            self._target.log(PoseInFrame(timestamp=stamp, frame_id=self._frame,
                                         pose=_pose(frame.target)), log_time=ns)
        self._path.log(PosesInFrame(timestamp=stamp, frame_id=self._frame,
                                    poses=[_pose(p, self._yaw) for p in frame.moved]),
                       log_time=ns)
        self._status.log({'data': frame.status, 'tick': frame.tick}, log_time=ns)
        if gap is not None:
            self._distance.log({'data': gap, 'tick': frame.tick}, log_time=ns)

    def _entities(self, frame: LiveFrame, gap: Optional[float],
                  stamp: Timestamp) -> List[SceneEntity]:
        f = self._frame
        chaser_trail, target_trail = self._trails
        out = [SceneEntity(timestamp=stamp, frame_id=f, id='chaser',
                           spheres=[SpherePrimitive(pose=_pose(frame.chaser),
                                                    size=Vector3(x=0.3, y=0.3, z=0.3),
                                                    color=_rgba(0.1, 0.4, 1.0))]),
               SceneEntity(timestamp=stamp, frame_id=f, id='trails', lines=[
                   LinePrimitive(type=LinePrimitiveLineType.LineStrip, pose=_pose((0.0, 0.0)),
                                 thickness=0.03, color=color,
                                 points=[_p3(p) for p in trail])
                   for trail, color in ((chaser_trail, _rgba(0.1, 0.4, 1.0, 0.8)),
                                        (target_trail, _rgba(1.0, 0.6, 0.0, 0.8)))
                   if len(trail) >= 2])]
        text = frame.status if gap is None else f'{frame.status}  {gap:.2f} m'
        out.append(SceneEntity(timestamp=stamp, frame_id=f, id='status', texts=[TextPrimitive(
            pose=_pose((frame.chaser[0], frame.chaser[1] + 0.6), z=0.5), billboard=True,
            font_size=0.4, scale_invariant=False, color=_rgba(1.0, 1.0, 1.0), text=text)]))
        if frame.target is not None:
            d = max(2.0 * self._radius, 0.1)
            out.append(SceneEntity(timestamp=stamp, frame_id=f, id='target', spheres=[
                SpherePrimitive(pose=_pose(frame.target), size=Vector3(x=d, y=d, z=d),
                                color=_rgba(1.0, 0.6, 0.0, 0.6))]))
        return out

    def _close_mcap(self) -> None:
        if self._mcap is not None:
            mcap, self._mcap = self._mcap, None
            mcap.close()

    def close(self) -> None:
        """Stop the server and finish the MCAP file; safe to call twice."""
        server, self._server = self._server, None
        try:
            if server is not None:
                server.stop()
        finally:
            self._close_mcap()

    def __enter__(self) -> 'LiveView':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class _Listener(foxglove.ServerListener):
    """Note subscriptions; a new subscriber to the obstacles gets them again (latched)."""

    def __init__(self, view: LiveView) -> None:
        self._view = view

    def on_subscribe(self, client, channel) -> None:
        if channel.topic == CHANNELS[0]:
            self._view._resend_obstacles()
        self._view._subscribed.set()


def play(view: LiveView, frames: Iterable[LiveFrame], rate: float, speed: float = 1.0,
         clock: Callable[[], float] = time.monotonic,
         sleep: Callable[[float], None] = time.sleep) -> int:
    """
    Send the frames at ``rate * speed`` per second, paced against ``clock``; return how many.

    A late frame is sent at once and the pace resumes from it (no burst to catch up).

    :param view: where to send them
    :param frames: the ticks, in order
    :param rate: ticks per second of the run at speed 1 (the planner's ``tick_rate``)
    :param speed: playback speed factor (2: twice as fast)
    :param clock: monotonic seconds
    :param sleep: waits that many seconds
    """
    period = 1.0 / (rate * speed)
    due = clock()
    n = 0
    for frame in frames:
        wait = due - clock()
        if wait > 0:
            sleep(wait)
        else:
            due = clock()
        view.show(frame)
        n += 1
        due += period
    return n


# --- the flags of chase sim --live and chase demo --live --------------------------------------

def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f'must be finite and > 0, got {text}')
    return v


def _port(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a port number, got {text!r}') from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f'a port is 0 to 65535, got {v}')
    return v


def _rate(text: str) -> float:
    try:
        return TICK_RATE.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_live_arguments(p: argparse.ArgumentParser, paced: bool = True) -> None:
    """
    Add ``--live`` and its options to a subcommand's parser.

    :param p: the parser
    :param paced: also add ``--live-rate`` and ``--live-speed`` (a run replayed from its trace;
        ``chase demo`` runs in real time already)
    """
    g = p.add_argument_group('live view (Foxglove WebSocket, no ROS graph)')
    g.add_argument('--live', action='store_true',
                   help='serve the run to Foxglove on ws://127.0.0.1:PORT, in real time')
    g.add_argument('--live-port', type=_port, default=DEFAULT_PORT, metavar='PORT',
                   help=f'TCP port on localhost, 0 for any free one (default {DEFAULT_PORT})')
    g.add_argument('--live-mcap', metavar='FILE.mcap',
                   help='also write the live channels to this MCAP file (must not exist)')
    g.add_argument('--live-wait', action='store_true',
                   help='start the run only once a client has subscribed')
    g.add_argument('--live-hold', type=_positive, default=1.0, metavar='S',
                   help='seconds the server stays up after the last tick (default 1)')
    if paced:
        g.add_argument('--live-rate', type=_rate, default=TICK_RATE.default, metavar='HZ',
                       help=f'ticks per second at speed 1 (default {TICK_RATE.default:g}, '
                       "the planner's tick_rate)")
        g.add_argument('--live-speed', type=_positive, default=1.0, metavar='F',
                       help='playback speed factor (default 1: real time)')


def open_live(args: argparse.Namespace, capture_radius: float,
              say: Callable[[str], None] = lambda line: print(line, file=sys.stderr)
              ) -> Optional[LiveView]:
    """
    Start the live view the flags ask for; None without ``--live``.

    :param args: parsed flags of :func:`add_live_arguments`
    :param capture_radius: the disc drawn around the target
    :param say: where the address goes (stderr: stdout keeps the summary line alone)
    :raises UsageError: a live flag without ``--live``, the port taken, the MCAP file exists
    """
    if not args.live:
        if args.live_mcap or args.live_wait:
            raise UsageError('--live-mcap and --live-wait need --live')
        return None
    try:
        view = LiveView(port=args.live_port, mcap=args.live_mcap,
                        capture_radius=capture_radius)
    except LiveError as exc:
        raise UsageError(str(exc)) from None
    say(f'live: serving on {view.url} (Foxglove: Open connection, Foxglove WebSocket)'
        + (f', writing {args.live_mcap}' if args.live_mcap else ''))
    if args.live_wait:
        say('live: waiting for a client to subscribe')
        try:
            view.wait_for_subscriber()
        except BaseException:
            view.close()
            raise
    return view


def frames_of_trace(trace: Trace) -> Iterable[LiveFrame]:
    """Yield the frames of a trace (docs/design.md section 5.6), tick 0 first."""
    for t in trace['ticks']:
        yield LiveFrame(int(t['tick']), tuple(t['chaser']), tuple(t['target']),
                        str(t['state']), tuple(tuple(p) for p in t['moved']))


def serve_trace(view: LiveView, trace: Trace, obstacles: Sequence[Polygon],
                args: argparse.Namespace) -> int:
    """
    Send a finished run through ``view`` in real time, hold, then close the view.

    :param view: the open live view (closed on return, also on Ctrl-C)
    :param trace: the run
    :param obstacles: the obstacles the chaser planned around
    :param args: the flags (``--live-rate``, ``--live-speed``, ``--live-hold``)
    :return: the number of ticks sent
    """
    try:
        view.show_obstacles(obstacles)
        n = play(view, frames_of_trace(trace), args.live_rate, args.live_speed)
        time.sleep(args.live_hold)   # the clients' queues drain before the server stops
        return n
    finally:
        view.close()
