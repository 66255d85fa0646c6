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
A recorded chase: the chase topics of a bag, decoded.

:func:`load_run` finds the planner's topics (in whatever namespace they were recorded) and
decodes them into a :class:`Run`; :func:`trace_from_run` turns a run into a trace for plotting,
:func:`obstacle_polygons` gives its final obstacle set. A GPS chase (docs/design.md section 11):
:func:`run_frame` is the map frame the planner used, :func:`fix_targets` the recorded target
fixes as the planner took them. The container itself (reading, writing,
repairing the MCAP file) is :mod:`chase_planner.io.bag`.

A damaged bag: a chase topic of another type than the planner publishes is left out (a
``chaser/cmd_pose`` of another type is an error), and a message whose CDR does not decode is
skipped; both are counted in :attr:`Run.notes`.
"""

import dataclasses
import json
import logging
import math
import os
from typing import Any, Dict, Iterable, List, Optional, Tuple

from chase_planner.core.geo import fix_position, FixError, frame_from_values, LocalFrame
from chase_planner.core.obstacles import ObstacleError, ObstacleStore
from chase_planner.core.params import step_per_tick
from chase_planner.core.status import BEFORE_CHASE, Outcome, Status, VERDICTS
from chase_planner.core.trace import make_trace, Trace, trace_tick, TraceTick
from chase_planner.io.bag import bag_topics, BagError, read_messages

__all__ = ['RUN_TOPICS', 'Run', 'Stamped', 'find_topic', 'find_topics', 'fix_targets',
           'load_run', 'obstacle_polygons', 'run_frame', 'trace_from_run']

logger = logging.getLogger(__name__)


#: the chase topics a run is read from, relative to the planner's namespace
RUN_TOPICS = ('chaser/cmd_pose', 'target/pose', 'chase/status', 'obstacles', 'chaser/path',
              'chase/params', 'diagnostics',
              # the Earth (docs/design.md section 11)
              'target/fix', 'map/datum',
              # the body (docs/design.md section 18)
              'odom',
              # the laser scanner (docs/design.md section 21)
              'scan', 'chase/local_grid')
#: the type of each chase topic, as the planner publishes it
RUN_TYPES = {
    'chaser/cmd_pose': 'geometry_msgs/msg/PoseStamped',
    'target/pose': 'geometry_msgs/msg/PoseStamped',
    'chase/status': 'std_msgs/msg/String',
    'obstacles': 'geometry_msgs/msg/PolygonInstanceStamped',
    'chaser/path': 'nav_msgs/msg/Path',
    'chase/params': 'std_msgs/msg/String',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    'target/fix': 'sensor_msgs/msg/NavSatFix',
    'map/datum': 'sensor_msgs/msg/NavSatFix',
    'odom': 'nav_msgs/msg/Odometry',
    'scan': 'sensor_msgs/msg/LaserScan',
    'chase/local_grid': 'nav_msgs/msg/OccupancyGrid',
}


def find_topics(topics: Iterable[str], relative: str) -> List[str]:
    """Return the topics named ``relative`` in any namespace, e.g. ``/ns/chase/status``."""
    return sorted(name for name in topics
                  if name == '/' + relative or name.endswith('/' + relative))


def find_topic(topics: Iterable[str], relative: str,
               namespace: Optional[str] = None) -> Optional[str]:
    """
    Return the topic named ``relative`` in ``namespace``, or in some namespace if it is None.

    :param topics: fully qualified topic names
    :param relative: e.g. ``chase/status``
    :param namespace: e.g. ``/robot1`` or ``/``
    """
    if namespace is not None:
        name = namespace.rstrip('/') + '/' + relative
        return name if name in set(topics) else None
    found = find_topics(topics, relative)
    return found[0] if found else None


def _planner_namespace(path: 'os.PathLike[str] | str', topics: Iterable[str]) -> str:
    """Return the namespace of the one planner whose chaser/cmd_pose the bag holds."""
    cmds = find_topics(topics, 'chaser/cmd_pose')
    if not cmds:
        raise BagError(f'{path}: no chaser/cmd_pose topic; not a chase recording')
    if len(cmds) > 1:
        raise BagError(f'{path}: the chase of several planners ({", ".join(cmds)}); record one '
                       'namespace per bag')
    return cmds[0][:-len('chaser/cmd_pose')] or '/'


def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


@dataclasses.dataclass(frozen=True)
class Stamped:
    """
    One recorded item.

    :param log_ns: the recorder's log time (ns)
    :param stamp_ns: the message header stamp (ns), 0 for messages without a header
    :param value: the payload: a point, a status word, a decoded message, a polyline
    :param msg: the decoded message (poses only)
    """

    log_ns: int
    stamp_ns: int
    value: Any
    msg: Any = None


@dataclasses.dataclass
class Run:
    """
    The chase topics of a bag, decoded (each list in log-time order).

    :param params: the planner's first effective parameters from ``chase/params`` (or None)
    :param cmd: ``chaser/cmd_pose``, one per planner tick, value (x, y)
    :param targets: ``target/pose``, value (x, y)
    :param statuses: ``chase/status``, value the status word
    :param obstacles: ``obstacles``, value the decoded PolygonInstanceStamped
    :param paths: ``chaser/path``, value the polyline
    :param method: the planning method (from the params or the diagnostics)
    :param param_changes: every ``chase/params`` message, value the parameters
    :param notes: what was left out of a damaged bag (topics of another type, messages that do
        not decode), one line each
    :param skipped: messages left out because they do not decode
    :param fixes: ``target/fix``, value (longitude, latitude) as recorded (unchecked)
    :param datum: the first ``map/datum``, (latitude, longitude), or None
    :param odom: ``odom``, value (x, y, yaw) in the odom frame
    :param scans: ``scan``, value the decoded LaserScan
    :param grids: ``chase/local_grid``, value the decoded OccupancyGrid
    """

    params: Optional[Dict[str, Any]]
    cmd: List[Stamped]
    targets: List[Stamped]
    statuses: List[Stamped]
    obstacles: List[Stamped]
    paths: List[Stamped]
    method: Optional[str] = None
    param_changes: List[Stamped] = dataclasses.field(default_factory=list)
    notes: List[str] = dataclasses.field(default_factory=list)
    skipped: int = 0
    fixes: List[Stamped] = dataclasses.field(default_factory=list)
    datum: Optional[Tuple[float, float]] = None
    odom: List[Stamped] = dataclasses.field(default_factory=list)
    scans: List[Stamped] = dataclasses.field(default_factory=list)
    grids: List[Stamped] = dataclasses.field(default_factory=list)

    def status_at(self, log_ns: int) -> Optional[str]:
        """Return the last status word logged at or before ``log_ns``."""
        word = None
        for s in self.statuses:
            if s.log_ns > log_ns:
                break
            word = s.value
        return word


def _chase_topics(path: 'os.PathLike[str] | str', topics: Dict[str, Any],
                  notes: List[str]) -> Dict[str, str]:
    """Return topic -> relative name of the chase topics to read, each of its planner type."""
    namespace = _planner_namespace(path, topics)
    by_topic = {}
    for rel in RUN_TOPICS:
        name = find_topic(topics, rel, namespace)
        if name is None:
            continue
        msgtype = topics[name].msgtype
        if msgtype == RUN_TYPES[rel]:
            by_topic[name] = rel
        elif rel == 'chaser/cmd_pose':
            raise BagError(f'{path}: {name} is of type {msgtype}, not {RUN_TYPES[rel]}; not a '
                           'chase recording')
        else:
            notes.append(f'{name} is of type {msgtype}, not {RUN_TYPES[rel]}: left out')
    return by_topic


def _add(run: Run, rel: str, log_ns: int, msg: Any) -> None:
    """Add one decoded message of the chase topic ``rel`` to the run."""
    if rel in ('chaser/cmd_pose', 'target/pose'):
        p = msg.pose.position
        item = Stamped(log_ns, _stamp_ns(msg.header), (float(p.x), float(p.y)), msg)
        (run.cmd if rel == 'chaser/cmd_pose' else run.targets).append(item)
    elif rel == 'chase/status':
        run.statuses.append(Stamped(log_ns, 0, msg.data))
    elif rel == 'obstacles':
        run.obstacles.append(Stamped(log_ns, _stamp_ns(msg.header), msg))
    elif rel == 'chaser/path':
        pts = [(float(q.pose.position.x), float(q.pose.position.y)) for q in msg.poses]
        run.paths.append(Stamped(log_ns, _stamp_ns(msg.header), pts))
    elif rel == 'chase/params':
        try:
            values = json.loads(msg.data)
        except ValueError:
            values = None
        if not isinstance(values, dict):
            note = 'a chase/params message is not a JSON object: ignored'
            if note not in run.notes:
                run.notes.append(note)
            return
        run.param_changes.append(Stamped(log_ns, 0, values))
        if run.params is None:
            run.params = values
    elif rel == 'target/fix':
        run.fixes.append(Stamped(log_ns, _stamp_ns(msg.header),
                                 (float(msg.longitude), float(msg.latitude)), msg))
    elif rel == 'odom':
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        run.odom.append(Stamped(log_ns, _stamp_ns(msg.header), (float(p.x), float(p.y), yaw)))
    elif rel == 'scan':
        run.scans.append(Stamped(log_ns, _stamp_ns(msg.header), msg))
    elif rel == 'chase/local_grid':
        run.grids.append(Stamped(log_ns, _stamp_ns(msg.header), msg))
    elif rel == 'map/datum' and run.datum is None:
        run.datum = (float(msg.latitude), float(msg.longitude))
    elif rel == 'diagnostics' and run.method is None:
        for status in msg.status:
            for kv in status.values:
                if kv.key == 'method':
                    run.method = kv.value


def load_run(path: 'os.PathLike[str] | str') -> Run:
    """
    Read the chase topics of a bag, recorded in any namespace.

    The planner's namespace is that of ``chaser/cmd_pose``; the other topics are read from the
    same namespace only (a topic of that name elsewhere belongs to another robot). A message
    whose CDR does not decode is skipped and counted (:attr:`Run.skipped`, :attr:`Run.notes`).

    :param path: the bag directory
    :raises BagError: not a readable bag, no ``chaser/cmd_pose`` in it (or of another type), or
        several
    """
    notes: List[str] = []
    by_topic = _chase_topics(path, bag_topics(path), notes)
    run = Run(None, [], [], [], [], [], notes=notes)
    skipped: Dict[str, int] = {}
    for m in read_messages(path, list(by_topic)):
        try:
            msg = m.decode()
        except BagError as exc:
            logger.info('%s', exc)
            skipped[m.topic] = skipped.get(m.topic, 0) + 1
            continue
        _add(run, by_topic[m.topic], m.timestamp, msg)
    if skipped:
        run.skipped = sum(skipped.values())
        run.notes.append(f'{run.skipped} message(s) skipped: their CDR does not decode ('
                         + ', '.join(f'{t}: {n}' for t, n in sorted(skipped.items())) + ')')
    if run.params and isinstance(run.params.get('method'), str) and run.params['method']:
        run.method = run.params['method']
    return run


def obstacle_polygons(run: Run) -> List[Any]:
    """
    Return the final obstacle set of a run, as the planner kept it.

    Each message goes through the planner's obstacle pipeline (``core.obstacles``): upsert by
    id, an empty polygon removes it, a rejected one keeps the last valid set, a message in
    another frame than the recorded ``frame_id`` is dropped.
    """
    store = ObstacleStore()
    frame = (run.params or {}).get('frame_id')
    for item in run.obstacles:
        msg = item.value
        if frame is not None and msg.header.frame_id != frame:
            continue
        oid = int(msg.polygon.id)
        try:
            store.apply(oid, [(p.x, p.y) for p in msg.polygon.polygon.points])
        except ObstacleError as exc:
            logger.info('%s', exc)
    return store.polygons()


def run_frame(run: Run, map_frame: Optional[LocalFrame] = None) -> Optional[LocalFrame]:
    """
    Return the map frame the run's planner used (docs/design.md section 11), or None.

    The recorded ``datum_latitude`` / ``datum_longitude`` when set, else the datum the planner
    published on ``map/datum``, else ``map_frame`` (a geographic map's own datum, the centre of
    its box, as the planner takes it).

    :param run: the decoded bag
    :param map_frame: the frame of the run's geographic ``map_file``, if known
    """
    params = run.params or {}
    lat, lon = _real(params, 'datum_latitude'), _real(params, 'datum_longitude')
    candidates = [(lat, lon)] if lat is not None and lon is not None else []
    if run.datum is not None:
        candidates.append(run.datum)
    for la, lo in candidates:
        try:
            frame = frame_from_values(la, lo)
        except ValueError:
            continue       # a damaged value: the next source
        if frame is not None:
            return frame
    return map_frame


def fix_targets(run: Run, frame: LocalFrame) -> List[Stamped]:
    """
    Return the recorded target fixes the planner accepts, value the map-frame point.

    Each fix is checked and converted as the planner does (:func:`core.geo.fix_position`: a
    fix without a fix status, not finite or out of range is dropped).

    :param run: the decoded bag
    :param frame: the map frame of the run (:func:`run_frame`)
    """
    out: List[Stamped] = []
    for f in run.fixes:
        try:
            point = fix_position(frame, f.msg.status.status, f.msg.latitude, f.msg.longitude,
                                 'target fix')
        except FixError as exc:
            logger.info('%s', exc)
            continue
        out.append(Stamped(f.log_ns, f.stamp_ns, point, f.msg))
    return out


def _moved(prev: Tuple[float, float], cur: Tuple[float, float],
           path: Optional[List[Tuple[float, float]]]) -> List[List[float]]:
    """Return the polyline travelled in one tick: the tick's path up to the command pose."""
    if path:
        for i, q in enumerate(path):
            if abs(q[0] - cur[0]) <= 1e-9 and abs(q[1] - cur[1]) <= 1e-9:
                pts = path[:i + 1]
                if abs(pts[0][0] - prev[0]) > 1e-9 or abs(pts[0][1] - prev[1]) > 1e-9:
                    pts = [prev] + pts
                return [list(p) for p in pts]
    return [list(prev), list(cur)]


def _recorded_ticks(run: Run, start: Tuple[float, float],
                    targets: Optional[List[Stamped]] = None) -> List[TraceTick]:
    """Return one trace tick per ``chaser/cmd_pose``, tick 0 the start."""
    paths = {p.stamp_ns: p.value for p in run.paths}
    targets = run.targets if targets is None else targets
    first_target = targets[0].value if targets else start
    ticks = [trace_tick(0, first_target, start, Status.IDLE, [start])]
    ti = 0
    target = None
    prev = start
    for k, c in enumerate(run.cmd, 1):
        while ti < len(targets) and targets[ti].log_ns <= c.log_ns:
            target = targets[ti].value
            ti += 1
        # the planner publishes the status word after the command pose of the same tick
        until = run.cmd[k].log_ns - 1 if k < len(run.cmd) else 2 ** 63 - 1
        ticks.append(trace_tick(k, target or first_target, c.value,
                                run.status_at(until) or Status.IDLE,
                                _moved(prev, c.value, paths.get(c.stamp_ns))))
        prev = c.value
    return ticks


def _chase_ticks(ticks: List[TraceTick]) -> List[TraceTick]:
    """Leave out the holds before the chase (IDLE, WAITING_FOR_MAP) and after the verdict."""
    first = next((i for i, t in enumerate(ticks) if i and t['state'] not in BEFORE_CHASE),
                 len(ticks))
    ticks = ticks[:1] + ticks[first:]
    for i, t in enumerate(ticks):
        t['tick'] = i
    ticks[0]['target'] = ticks[1]['target'] if len(ticks) > 1 else ticks[0]['target']
    ticks[0]['targets'] = [ticks[0]['target']]
    end = next((i for i, t in enumerate(ticks) if t['state'] in VERDICTS), None)
    return ticks if end is None else ticks[:end + 1]


def trace_from_run(run: Run) -> Trace:
    """
    Return a trace (the keys of docs/design.md section 5.6) of a recorded run, for plotting.

    Tick ``k`` is the ``k``-th ``chaser/cmd_pose``; its target is the last target logged
    before it, its state the last status word logged before the next tick. Ticks before the
    chase (IDLE before the first target, WAITING_FOR_MAP before the obstacles) and after
    CAPTURED or UNREACHABLE (holds) are left out, so the tick count is that of the chase. A
    run with a datum (docs/design.md section 11) gains the key ``datum`` ([latitude,
    longitude]); its targets are the accepted ``target/fix`` messages when the planner took
    them from there (``target_source: fix``).
    """
    params = run.params or {}
    sx, sy = _real(params, 'start_x'), _real(params, 'start_y')
    if sx is not None and sy is not None:
        start = (sx, sy)
    elif run.cmd:
        start = run.cmd[0].value
    else:
        raise BagError('the bag has no chaser/cmd_pose message and chase/params no start_x, '
                       'start_y: nothing to draw')
    frame = run_frame(run)
    targets = (fix_targets(run, frame) if frame is not None
               and params.get('target_source') == 'fix' else None)
    ticks = _recorded_ticks(run, start, targets)
    kinematics = params.get('kinematics')
    body = kinematics in ('diff_drive', 'ackermann') and bool(run.odom)
    if body:
        _body_poses(run, ticks, params)
    ticks = _chase_ticks(ticks)
    step = None
    speed, rate = _real(params, 'chaser_speed'), _real(params, 'tick_rate')
    if speed is not None and rate:
        step = step_per_tick(speed, rate)
    trace = make_trace(run.method or 'unknown', step, None, _real(params, 'capture_radius'),
                       _real(params, 'robot_radius'), Outcome.of(ticks[-1]['state']).value,
                       ticks)
    if frame is not None:
        trace['datum'] = [frame.latitude, frame.longitude]  # type: ignore[typeddict-unknown-key]
    if body:
        trace['kinematics'] = kinematics   # type: ignore[typeddict-unknown-key]
    return trace


def _body_poses(run: Run, ticks: List[TraceTick], params: Dict[str, Any]) -> None:
    """
    Put a diff_drive or ackermann body where its odometry says, with its heading.

    Tick k's body is the last ``odom`` logged before the next ``chaser/cmd_pose`` (the plant
    answers each tick's ``cmd_vel``), placed in ``frame_id`` by ``odom_origin``; its ``moved``
    is the segment from the tick before. Ticks before the first odometry keep the plan's point.
    """
    origin = params.get('odom_origin')
    try:
        ox, oy, oyaw = (float(v) for v in origin)      # type: ignore[union-attr]
    except (TypeError, ValueError):
        ox, oy, oyaw = 0.0, 0.0, 0.0
    c, s = math.cos(oyaw), math.sin(oyaw)
    oi = 0
    pose = None
    prev = ticks[0]['chaser']
    for k, t in enumerate(ticks[1:], 1):
        until = run.cmd[k].log_ns - 1 if k < len(run.cmd) else 2 ** 63 - 1
        while oi < len(run.odom) and run.odom[oi].log_ns <= until:
            pose = run.odom[oi].value
            oi += 1
        if pose is None:
            continue
        x, y, yaw = pose
        here = [ox + c * x - s * y, oy + s * x + c * y]
        t['chaser'], t['chasers'] = here, [here]
        t['moved'] = [list(prev), here]
        t['heading'] = math.atan2(math.sin(oyaw + yaw), math.cos(oyaw + yaw))  # type: ignore
        prev = here


def _real(params: Dict[str, Any], key: str) -> Optional[float]:
    """Return a recorded parameter if it is a finite real number (not a bool), else None."""
    value = params.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) else None
