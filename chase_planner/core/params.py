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
Every parameter of the package in one place: name, type, default, unit, range, description.

Each parameter is one :class:`Spec`, defined once here. A node's parameters are a table of
specs; :func:`values_class` makes the table's frozen dataclass, whose constructor checks and
normalizes every value (an integer given for a double becomes a float) and then the table's
cross-parameter rules. Everything else derives from the specs: the ROS layer's descriptors and
on-set validation (``chase_planner.ros.params``), the ``chase sim`` flags, replay's and the bag
reader's planning configuration (:meth:`PlannerParams.from_mapping`, ``.config``).
h = chaser_speed / tick_rate is computed in one place, :func:`step_per_tick`.

Adding a parameter: one :class:`Spec` in the right table (plus its use and its test).
"""

from dataclasses import dataclass, field, fields, make_dataclass
import difflib
import enum
import math
from typing import Any, Callable, Dict, Iterable, Mapping, Optional, Sequence, Tuple, Type

from chase_planner.core.geometry import MAX_COORDINATE, Point, shown
from chase_planner.core.target import bounds_around, MOTIONS
from chase_planner.errors import UsageError

__all__ = [
    'CONFIG_SPECS', 'EMULATOR_SPECS', 'GEO_SPECS', 'GpsOutput', 'Intercept', 'INTERCEPT_SPECS',
    'Method', 'OBSTACLE_MAP_SPECS', 'ParamError',
    'PLANNER_SPECS', 'PlannerConfig', 'PlannerParams', 'EmulatorParams', 'ObstacleMapParams',
    'RECORDER_SPECS', 'RecorderParams', 'Spec', 'as_mapping', 'chaser_defaults', 'spec_of',
    'step_per_tick', 'target_defaults', 'TargetSource', 'unknown_names', 'values_class',
    'wait_defaults',
    'GRID_SPECS', 'GridOptions',  # occupancy grids
    'FLEET_SIM_SPECS', 'FLEET_SPECS', 'FleetParams', 'Spare',
    'BODY_SPECS', 'BodyParams', 'CMD_VEL_SPECS', 'Kinematics',  # the body (section 18)
    'TARGET_MOTIONS', 'TRACK_MOTION', 'TRACK_SPECS',  # recorded tracks (section 19)
]

#: the largest coordinate a position parameter may have: the core's working range, m
BIG = MAX_COORDINATE


class ParamError(UsageError, ValueError):
    """A parameter value that cannot be used; the message is one line naming the parameter."""


class Method(str, enum.Enum):
    """The avoidance methods (the values of the ``method`` parameter)."""

    SHORTEST_LEAP = 'shortest_leap'
    ITERATIVE_RECOVERY = 'iterative_recovery'
    BUG0 = 'bug0'
    BUG1 = 'bug1'
    BUG2 = 'bug2'
    VISIBILITY = 'visibility'
    DSTAR_LITE = 'dstar_lite'

    def __str__(self) -> str:
        return self.value


class Intercept(str, enum.Enum):
    """Where the chaser aims (the values of the ``intercept`` parameter)."""

    NONE = 'none'
    LEAD = 'lead'

    def __str__(self) -> str:
        return self.value


class Kinematics(str, enum.Enum):
    """The chaser's body (the values of the ``kinematics`` parameter, docs/design.md sec. 18)."""

    HOLONOMIC = 'holonomic'
    DIFF_DRIVE = 'diff_drive'
    ACKERMANN = 'ackermann'

    def __str__(self) -> str:
        return self.value


_KIND_WORDS = {bool: 'true or false', int: 'an integer', float: 'a number', str: 'a string'}


@dataclass(frozen=True)
class Spec:
    """
    One parameter: its name, default (whose type is the parameter's type), meaning and range.

    :param name: the parameter name, as nodes declare it and bags record it
    :param default: bool, int, float, str, or a tuple of floats or of strings
    :param description: what it means, without the unit
    :param unit: the unit ('' for none), e.g. ``m``, ``m/s``, ``Hz``
    :param lo: lower end of the range (numbers, and each value of a float array)
    :param hi: upper end of the range (inclusive)
    :param lo_open: the lower end is excluded (``> lo``)
    :param choices: the allowed values of a string parameter
    :param read_only: a change at run time makes no sense (nodes refuse it)
    :param constraints: further rules in words (array layout, file)
    """

    name: str
    default: Any
    description: str
    unit: str = ''
    lo: Optional[float] = None
    hi: Optional[float] = None
    lo_open: bool = False
    choices: Tuple[str, ...] = ()
    read_only: bool = False
    constraints: str = ''

    @property
    def kind(self) -> type:
        """Return the type of the parameter's values (of each element for an array)."""
        d = self.default
        return type(d[0]) if isinstance(d, tuple) else type(d)

    @property
    def is_array(self) -> bool:
        """Return True for an array parameter."""
        return isinstance(self.default, tuple)

    @property
    def doc(self) -> str:
        """Return the description with its unit, as descriptors and messages show it."""
        return f'{self.description}, {self.unit}' if self.unit else self.description

    def range_text(self) -> str:
        """Return the allowed values in words, for messages and descriptors."""
        if self.choices:
            return 'one of ' + ', '.join(self.choices)
        if self.lo is not None:
            left = '(' if self.lo_open else '['
            if self.kind is int:
                return f'must be in {left}{int(self.lo)}, {int(self.hi)}]'
            return f'must be in {left}{self.lo:g}, {self.hi:g}]'
        return self.constraints or 'invalid'

    def type_text(self) -> str:
        """Return the parameter's type in words."""
        word = _KIND_WORDS[self.kind]
        if self.is_array:
            return ('an array of doubles (write [1.0, 2.0])' if self.kind is float
                    else 'an array of strings')
        return word

    def error(self, value: Any, why: str) -> ParamError:
        """Return the one-line error of a bad value of this parameter."""
        value = list(value) if isinstance(value, tuple) else value
        return ParamError(f"parameter '{self.name}' = {shown(value)}: {why} ({self.doc})")

    def check(self, value: Any) -> Any:
        """
        Return ``value`` checked and normalized (floats for doubles, tuples for arrays).

        :param value: the value to check
        :raises ParamError: wrong type, out of range or not one of the choices (one line)
        """
        if self.is_array:
            if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
                raise self.error(value, f'must be {self.type_text()}')
            out = tuple(self._scalar(v, value) for v in value)
        else:
            out = self._scalar(value, value)
        if self.choices and out not in self.choices:
            raise self.error(value, self.range_text())
        return out

    def _scalar(self, v: Any, whole: Any) -> Any:
        kind = self.kind
        if kind is float and isinstance(v, int) and not isinstance(v, bool):
            try:
                v = float(v)
            except OverflowError:         # an integer beyond the float range
                raise self.error(whole, self.range_text()) from None
        elif kind is str and isinstance(v, str):
            v = str.__str__(v)  # a Method member is its plain name
        if type(v) is not kind:
            raise self.error(whole, f'must be {self.type_text()}')
        if self.lo is not None:
            low_ok = v > self.lo if self.lo_open else v >= self.lo
            if not ((kind is int or math.isfinite(v)) and low_ok and v <= self.hi):
                raise self.error(whole, self.range_text())
        return v

    def parse(self, text: str) -> Any:
        """
        Return the value a command-line word gives this parameter.

        :raises ValueError: the word is not a value of the parameter (one line)
        """
        try:
            if self.kind is bool:
                value: Any = {'true': True, 'false': False}[text.lower()]
            elif self.kind in (int, float) and not self.is_array:
                value = self.kind(text)
            elif self.is_array:
                value = tuple(self.kind(v) for v in text.split(','))
            else:
                value = text
        except (KeyError, ValueError):
            raise ValueError(f'expected {self.type_text()}, got {text!r}') from None
        try:
            return self.check(value)
        except ParamError:
            raise ValueError(f'{text}: {self.range_text()}') from None


def spec_of(specs: Iterable[Spec], name: str) -> Spec:
    """Return the spec called ``name`` of a table."""
    for s in specs:
        if s.name == name:
            return s
    raise KeyError(name)


def step_per_tick(speed: float, rate: float) -> float:
    """Return the step per tick of a speed at a tick rate: h = speed / rate (m)."""
    return speed / rate


def _check_frame(obj: Any) -> None:
    frame = obj.frame_id
    if not frame or any(c.isspace() for c in frame) or frame.startswith('/'):
        raise spec_of(obj.SPECS, 'frame_id').error(
            frame, 'must be a non-empty frame name without spaces or a leading slash')


def values_class(name: str, specs: Sequence[Spec], doc: str,
                 checks: Sequence[Callable[[Any], None]] = (),
                 namespace: Optional[Dict[str, Any]] = None) -> Type[Any]:
    """
    Make the frozen dataclass of a parameter table: one field per spec, with its default.

    The constructor checks every value against its spec (:meth:`Spec.check`), stores the
    normalized value and then runs ``checks`` (rules between parameters), so an instance is
    always valid. ``from_mapping`` builds one from a name -> value mapping.

    :param name: the class name
    :param specs: the table
    :param doc: the class docstring
    :param checks: functions of the instance that raise :class:`ParamError`
    :param namespace: further methods and properties of the class
    """
    table = tuple(specs)

    def __post_init__(self: Any) -> None:
        for s in table:
            object.__setattr__(self, s.name, s.check(getattr(self, s.name)))
        for rule in checks:
            rule(self)

    def from_mapping(cls: Type[Any], values: Mapping[str, Any]) -> Any:
        """Return the parameters of ``values`` (missing names and nulls get their defaults)."""
        known = {s.name for s in table}
        return cls(**{k: v for k, v in values.items() if k in known and v is not None})

    ns: Dict[str, Any] = {'__post_init__': __post_init__, '__doc__': doc, 'SPECS': table,
                          'from_mapping': classmethod(from_mapping)}
    ns.update(namespace or {})
    return make_dataclass(name, [(s.name, s.kind if not s.is_array else tuple,
                                  field(default=s.default)) for s in table],
                          frozen=True, namespace=ns)


def as_mapping(obj: Any) -> Dict[str, Any]:
    """Return the fields of a parameter dataclass as name -> value."""
    return {f.name: getattr(obj, f.name) for f in fields(obj)}


def unknown_names(specs: Iterable[Spec], names: Iterable[str]) -> Dict[str, Optional[str]]:
    """Return each name no spec has, with the closest known name (or None)."""
    known = sorted({s.name for s in specs} | {'use_sim_time'})
    out: Dict[str, Optional[str]] = {}
    for n in sorted(set(names) - set(known)):
        close = difflib.get_close_matches(n, known, n=1)
        out[n] = close[0] if close else None
    return out


# --- the specs ---------------------------------------------------------------------------------

METHOD = Spec('method', Method.SHORTEST_LEAP.value, 'obstacle avoidance method',
              choices=tuple(m.value for m in Method))
CHASER_STEP = Spec('chaser_step', 0.5, 'h, chaser step per tick', 'm', 0.0, 1e3, lo_open=True)
CHASER_SPEED = Spec('chaser_speed', 1.0, 'chaser speed; the step per tick is h = '
                    'chaser_speed / tick_rate', 'm/s', 1e-3, 1e3)
TICK_RATE = Spec('tick_rate', 10.0, 'planning ticks per second', 'Hz', 0.1, 1e4)
CAPTURE_RADIUS = Spec('capture_radius', 0.3, 'eps, the target is captured within this distance',
                      'm', 0.0, 1e3)
PENDULUM_THRESHOLD = Spec('pendulum_threshold', 5, 'shortest_leap: consecutive direction flips '
                          'on one obstacle before the direction is locked (0: never)',
                          'flips', lo=0, hi=1000000)
REACHABILITY_GUARD = Spec('reachability_guard', True, 'report UNREACHABLE at once when chaser '
                          'and target lie in different free-space regions (false: the '
                          'behaviour of the paper)')
GRID_RESOLUTION = Spec('grid_resolution', 0.25, 'grid-based methods (dstar_lite): cell size',
                       'm', 1e-3, 100.0)
ROBOT_RADIUS = Spec('robot_radius', 0.0, 'obstacles are inflated by this radius', 'm',
                    0.0, 100.0)
TARGET_TIMEOUT = Spec('target_timeout', 1.0, 'a target older than this is lost (TARGET_LOST)',
                      's', 1e-3, 3600.0)
POSE_FEEDBACK = Spec('pose_feedback', False, 'plan from chaser/pose instead of integrating the '
                     'commands', read_only=True)
MAP_FILE = Spec('map_file', '', 'GeoJSON obstacle map loaded at start and on change (empty: '
                'none); obstacles from the obstacles topic are added; its scenario member gives '
                'the default start positions and bounds',
                constraints='a readable GeoJSON or map_server YAML file')
# before the map (docs/design.md section 17)
WAIT_FOR_OBSTACLES = Spec('wait_for_obstacles', True, 'hold with the status WAITING_FOR_MAP '
                          'until an obstacle set has come on the obstacles topic and been '
                          'built (default: true when map_file is empty at start, else false)')
OBSTACLES_TIMEOUT = Spec('obstacles_timeout', 0.0, 'with wait_for_obstacles: stop waiting '
                         'after this long, say so and plan with the obstacles there are (0: '
                         'wait for ever, as Nav2 does not plan without a map)', 's', 0.0,
                         86400.0)
TARGET_STEP = Spec('target_step', 0.25, 'a, largest target step per tick', 'm', 0.0, 1e3)
SEED = Spec('seed', 0, 'seed of the random walk', lo=0, hi=2 ** 31 - 1, read_only=True)

# interception and target estimation (docs/design.md section 13)
INTERCEPT = Spec('intercept', Intercept.NONE.value, 'where to aim: none, the sensed target (the '
                 'paper); lead, the earliest predicted target position the chaser can reach',
                 choices=tuple(i.value for i in Intercept))
INTERCEPT_HORIZON = Spec('intercept_horizon', 10.0, 'intercept lead: the furthest time ahead '
                         'the target is predicted', 's', 0.0, 3600.0)
MEASUREMENT_NOISE = Spec('measurement_noise', 0.1, 'target filter: standard deviation of a '
                         'sensed target position without its own covariance', 'm', 0.0, 1e3,
                         lo_open=True)
PROCESS_NOISE = Spec('process_noise', 1.0, "target filter: standard deviation of the target's "
                     'white acceleration, per square root of a second', 'm/s^2', 0.0, 1e3,
                     lo_open=True)
GATE = Spec('gate', 13.8, 'target filter: largest squared Mahalanobis distance of a measurement '
            'accepted (chi-square, 2 dof; 13.8 keeps 99.9 percent)', '', 0.0, 1e6, lo_open=True)
TARGET_SPEED_RATIO = Spec('target_speed_ratio', 0.0, "chase sim: the moving target's speed as "
                          "a fraction of the chaser's (0: use target_step)", '', 0.0, 100.0)
#: the planning parameters of interception (the end of CONFIG_SPECS and of PLANNER_SPECS)
INTERCEPT_SPECS: Tuple[Spec, ...] = (INTERCEPT, INTERCEPT_HORIZON, MEASUREMENT_NOISE,
                                     PROCESS_NOISE, GATE)


def _frame(what: str) -> Spec:
    return Spec('frame_id', 'map', what, read_only=True,
                constraints='a frame name; inputs in another frame are dropped')


def _start(axis: str, who: str) -> Spec:
    return Spec(f'start_{axis}', 0.0, f"{who} start {axis} (default: the map scenario's, "
                'else 0)', 'm', -BIG, BIG, read_only=True)


# --- the Earth: GPS fixes and geographic maps (docs/design.md section 11) -----------------------


class TargetSource(str, enum.Enum):
    """Where the planner takes the target from (the values of ``target_source``)."""

    POSE = 'pose'
    FIX = 'fix'

    def __str__(self) -> str:
        return self.value


class GpsOutput(str, enum.Enum):
    """What the target emulator publishes (the values of its ``output``)."""

    POSE = 'pose'
    FIX = 'fix'
    BOTH = 'both'

    def __str__(self) -> str:
        return self.value


#: the value of an unset datum parameter (a double, so the parameter's type stays fixed)
UNSET = math.nan

DATUM_LATITUDE = Spec('datum_latitude', UNSET, 'latitude of the map frame origin, the datum '
                      '(NaN: unset; the centre of a geographic map_file, else the first valid '
                      'fix)', 'deg', read_only=True,
                      constraints='NaN (unset) or in [-90, 90], set together with '
                      'datum_longitude')
DATUM_LONGITUDE = Spec('datum_longitude', UNSET, 'longitude of the map frame origin, the datum '
                       '(NaN: unset, see datum_latitude)', 'deg', read_only=True,
                       constraints='NaN (unset) or in [-180, 180], set together with '
                       'datum_latitude')
MAP_CRS = Spec('map_crs', '', 'CRS of a map_file that has no crs member (empty: the map frame, '
               "metres; 'EPSG:4326' for RFC 7946 longitude/latitude)", read_only=True,
               constraints="empty or a CRS pyproj knows ('EPSG:4326', 'OGC:CRS84', "
               "'EPSG:2249', a PROJ string)")
TARGET_SOURCE = Spec('target_source', TargetSource.POSE.value, 'where the target comes from: '
                     'target/pose (map frame) or target/fix (NavSatFix)', read_only=True,
                     choices=tuple(t.value for t in TargetSource))
GPS_OUTPUT = Spec('output', GpsOutput.POSE.value, 'what the target is published as: target/pose, '
                  'target/fix (NavSatFix, needs a datum) or both', read_only=True,
                  choices=tuple(o.value for o in GpsOutput))
GPS_NOISE = Spec('gps_noise', 0.0, 'target/fix: 1-sigma noise added to each horizontal axis',
                 'm', 0.0, 1e3)
GPS_STATUS = Spec('gps_status', 0, 'target/fix: status.status of the fixes (-2 UNKNOWN, '
                  '-1 NO_FIX, 0 FIX, 1 SBAS_FIX, 2 GBAS_FIX)', lo=-2, hi=2)
#: the specs of the map frame every node that reads a map or a fix shares
GEO_SPECS: Tuple[Spec, ...] = (DATUM_LATITUDE, DATUM_LONGITUDE, MAP_CRS)


def _check_datum(obj: Any) -> None:
    lat, lon = obj.datum_latitude, obj.datum_longitude
    if math.isnan(lat) != math.isnan(lon):
        s = spec_of(obj.SPECS, 'datum_latitude' if math.isnan(lat) else 'datum_longitude')
        raise s.error(math.nan, 'the datum needs both datum_latitude and datum_longitude '
                      '(or neither)')
    for name, bound in (('datum_latitude', 90.0), ('datum_longitude', 180.0)):
        v = getattr(obj, name)
        if math.isnan(v):
            object.__setattr__(obj, name, UNSET)  # one NaN object: equal values compare equal
        elif not (-bound <= v <= bound):
            s = spec_of(obj.SPECS, name)
            raise s.error(v, s.constraints)


# --- the body: kinematics, limits, the controller (docs/design.md section 18) ---------------

KINEMATICS = Spec('kinematics', Kinematics.HOLONOMIC.value, "the chaser's body: holonomic "
                  '(moves as planned, the default), diff_drive (unicycle: forward speed and turn '
                  'rate) or ackermann (car-like: forward speed and steering angle)',
                  read_only=True, choices=tuple(k.value for k in Kinematics))
MAX_ANGULAR_SPEED = Spec('max_angular_speed', 2.0, 'diff_drive, ackermann: largest turn rate',
                         'rad/s', 0.0, 1e3, lo_open=True)
MAX_LINEAR_ACCEL = Spec('max_linear_accel', 2.5, 'diff_drive, ackermann: largest change of the '
                        'forward speed per second, speeding up and braking', 'm/s^2', 0.0, 1e4,
                        lo_open=True)
MAX_ANGULAR_ACCEL = Spec('max_angular_accel', 3.2, 'diff_drive, ackermann: largest change of '
                         'the turn rate per second', 'rad/s^2', 0.0, 1e4, lo_open=True)
WHEELBASE = Spec('wheelbase', 0.5, 'ackermann: distance between the axles (the pose is the '
                 "rear axle's centre)", 'm', 0.0, 100.0, lo_open=True)
MAX_STEERING_ANGLE = Spec('max_steering_angle', 0.6, 'ackermann: largest steering angle; the '
                          'smallest turning radius is wheelbase / tan(max_steering_angle)',
                          'rad', 0.0, 1.5, lo_open=True)
ALLOW_REVERSE = Spec('allow_reverse', True, 'ackermann: drive backwards to a path behind the '
                     'body, and back out of a turn tighter than its circle (diff_drive turns '
                     'on the spot instead)')
CONTROL_HORIZON = Spec('control_horizon', 0.5, 'controller: a command is used only when the arc '
                       'it sweeps over the tick and this much longer (at least the braking '
                       'distance) stays out of the inflated obstacles', 's', 0.0, 60.0)
LOOKAHEAD_TIME = Spec('lookahead_time', 1.0, 'controller: the lookahead point lies this many '
                      'seconds of the current speed along the path (between a quarter and all '
                      'of chaser_speed times it)', 's', 0.0, 60.0, lo_open=True)
TRACK_MARGIN = Spec('track_margin', 0.1, 'diff_drive, ackermann: the method plans around the '
                    'obstacles inflated by this much more than robot_radius, so that the body '
                    'has room to follow its path (the controller checks the body against '
                    'robot_radius alone)', 'm', 0.0, 100.0)
ROTATE_TO_HEADING_ANGLE = Spec('rotate_to_heading_angle', 0.785, 'diff_drive: turn on the spot '
                               'while the lookahead point is further off the heading than this',
                               'rad', 0.0, 3.14)
#: the parameters of the body and its controller (``chase sim`` flags, the planner node)
BODY_SPECS: Tuple[Spec, ...] = (KINEMATICS, MAX_ANGULAR_SPEED, MAX_LINEAR_ACCEL,
                                MAX_ANGULAR_ACCEL, WHEELBASE, MAX_STEERING_ANGLE, ALLOW_REVERSE,
                                CONTROL_HORIZON, LOOKAHEAD_TIME, ROTATE_TO_HEADING_ANGLE,
                                TRACK_MARGIN)

BodyParams = values_class('BodyParams', BODY_SPECS, """
    The chaser's body and its controller (one field per spec of ``BODY_SPECS``).

    The largest forward speed is ``chaser_speed``, outside this table
    (``chase_planner.core.kinematics.Limits.of``).
    """)


def _check_odom_origin(obj: Any) -> None:
    s = spec_of(obj.SPECS, 'odom_origin')
    o = obj.odom_origin
    if len(o) != 3 or not all(math.isfinite(v) for v in o) or max(abs(o[0]), abs(o[1])) > BIG:
        raise s.error(o, s.constraints)
    frame = obj.odom_frame
    if not frame or any(c.isspace() for c in frame) or frame.startswith('/'):
        raise spec_of(obj.SPECS, 'odom_frame').error(
            frame, 'must be a non-empty frame name without spaces or a leading slash')


#: the planner node's velocity commands and odometry (docs/design.md section 18)
CMD_VEL_SPECS: Tuple[Spec, ...] = (
    Spec('cmd_vel_stamped', True, 'publish cmd_vel as geometry_msgs/TwistStamped (false: a '
         "plain Twist, as Nav2's enable_stamped_cmd_vel)", read_only=True),
    Spec('odom_feedback', False, "take the chaser's pose from odom (nav_msgs/Odometry)",
         read_only=True),
    Spec('odom_origin', (0.0, 0.0, 0.0), "the odom frame's pose in frame_id [x, y, yaw] (the "
         'stand-in for a map -> odom transform)', 'm, m, rad', read_only=True,
         constraints='[x, y, yaw], finite, |x|, |y| <= 1e6'),
    Spec('odom_timeout', 0.5, 'odom_feedback: odometry older than this stops the body (a zero '
         'command)', 's', 1e-3, 3600.0),
    Spec('odom_frame', 'odom', "odom_feedback: the frame odometry must be in (its header's "
         'frame_id); odom_origin places it in frame_id', read_only=True,
         constraints='a frame name without spaces or leading slash'),
)


def _check_scan(obj: Any) -> None:
    s = spec_of(obj.SPECS, 'scan_mount')
    m = obj.scan_mount
    if len(m) != 3 or not all(math.isfinite(v) for v in m) or max(abs(m[0]), abs(m[1])) > 100.0:
        raise s.error(m, s.constraints)
    frame = obj.scan_frame
    if any(c.isspace() for c in frame) or frame.startswith('/'):
        raise spec_of(obj.SPECS, 'scan_frame').error(
            frame, 'must be empty or a frame name without spaces or a leading slash')
    if obj.scan_window < obj.scan_resolution:
        raise spec_of(obj.SPECS, 'scan_window').error(
            obj.scan_window, f'must be at least scan_resolution ({obj.scan_resolution:g} m)')


#: the planner node's laser scanner: obstacles seen by a sensor_msgs/LaserScan, in a rolling
#: local grid (docs/design.md section 21)
SCAN_SPECS: Tuple[Spec, ...] = (
    Spec('scan_obstacles', False, 'take obstacles from scan (sensor_msgs/LaserScan) into a '
         'rolling local grid, unioned with the map', read_only=True),
    Spec('scan_mount', (0.0, 0.0, 0.0), "the scanner's pose on the robot [x, y, yaw] (no tf2)",
         'm, m, rad', read_only=True, constraints='[x, y, yaw], finite, |x|, |y| <= 100'),
    Spec('scan_frame', '', "the frame scans must be in (their header's frame_id; empty: any)",
         read_only=True, constraints='empty or a frame name without spaces or leading slash'),
    Spec('scan_window', 20.0, 'side of the square local grid around the chaser; cells that '
         'leave it are forgotten', 'm', 0.1, 500.0, read_only=True),
    Spec('scan_resolution', 0.1, 'cell side of the local grid', 'm', 0.01, 5.0, read_only=True),
    Spec('scan_mark_range', 10.0, 'hits further than this from the scanner are not marked', 'm',
         0.0, 1e3, lo_open=True, read_only=True),
    Spec('scan_clear_range', 10.0, 'a beam clears cells at most this far (a beam without a '
         'return too)', 'm', 0.0, 1e3, read_only=True),
    Spec('scan_target_radius', 0.5, "hits within this of the target's sensed position are not "
         'marked (the target is not an obstacle)', 'm', 0.0, 100.0, read_only=True),
    Spec('scan_pose_tolerance', 0.1, "a scan is placed with the chaser's pose nearest its stamp "
         'if that is at most this far from it; else it is dropped', 's', 0.0, 10.0,
         read_only=True),
    Spec('scan_max_age', 1.0, 'a scan stamped more than this before (or after) the clock is '
         'dropped', 's', 1e-3, 3600.0, read_only=True),
    Spec('scan_publish_grid', True, 'publish the local grid on chase/local_grid '
         '(nav_msgs/OccupancyGrid)', read_only=True),
)


# --- core planning configuration ----------------------------------------------------------------

#: the parameters one chase's planning depends on (the fields of PlannerConfig)
CONFIG_SPECS: Tuple[Spec, ...] = (METHOD, CHASER_STEP, CAPTURE_RADIUS, PENDULUM_THRESHOLD,
                                  REACHABILITY_GUARD, GRID_RESOLUTION,
                                  # the time between ticks, interception, the filter
                                  TICK_RATE) + INTERCEPT_SPECS

PlannerConfig = values_class('PlannerConfig', CONFIG_SPECS, """
    Everything one chase's planning depends on (one field per spec of ``CONFIG_SPECS``).

    :param method: avoidance method, a value of :class:`Method`.
    :param chaser_step: h, chaser step per tick, metres (> 0).
    :param capture_radius: eps, capture when |C - T| <= eps (>= 0).
    :param pendulum_threshold: Shortest Leap's consecutive flips before locking (0 = never).
    :param reachability_guard: report UNREACHABLE at once when C and T are in different
        free-space regions (ours; False gives the paper's behaviour).
    :param grid_resolution: cell size of grid-based methods, metres (> 0).
    :param tick_rate: ticks per second: the chaser speed is chaser_step * tick_rate and the
        filter's and the horizon's times are seconds (docs/design.md section 13).
    :param intercept: a value of :class:`Intercept`.
    :param intercept_horizon: how far ahead lead predicts, s.
    :param measurement_noise: the filter's position standard deviation, m.
    :param process_noise: the filter's white acceleration standard deviation, m/s^2.
    :param gate: the filter's chi-square gate (2 dof).
    """, namespace={
    'chaser_speed': property(lambda self: self.chaser_step * self.tick_rate,
                             doc='the chaser speed, h * tick_rate, m/s'),
})


# --- planner node ---------------------------------------------------------------------------

PLANNER_SPECS: Tuple[Spec, ...] = (
    METHOD, CHASER_SPEED, TICK_RATE, CAPTURE_RADIUS, PENDULUM_THRESHOLD, ROBOT_RADIUS,
    TARGET_TIMEOUT, _frame('frame of every pose, path and obstacle'), REACHABILITY_GUARD,
    POSE_FEEDBACK, _start('x', 'chaser'), _start('y', 'chaser'), MAP_FILE, GRID_RESOLUTION,
    # the Earth: GPS and geographic maps (docs/design.md section 11)
    *GEO_SPECS, TARGET_SOURCE,
) + INTERCEPT_SPECS + (  # interception (docs/design.md section 13)
    WAIT_FOR_OBSTACLES, OBSTACLES_TIMEOUT,  # before the map (docs/design.md section 17)
) + BODY_SPECS + CMD_VEL_SPECS + SCAN_SPECS  # the body (section 18), the scanner (section 21)


def _planner_config(self: Any) -> Any:
    """Return the core's planning configuration of these node parameters."""
    return PlannerConfig(
        **{s.name: getattr(self, s.name) for s in CONFIG_SPECS if s is not CHASER_STEP},
        chaser_step=step_per_tick(self.chaser_speed, self.tick_rate))


PlannerParams = values_class('PlannerParams', PLANNER_SPECS, """
    Validated parameters of the planner node (one field per spec of ``PLANNER_SPECS``).

    ``config`` is the core's :class:`PlannerConfig` of them, ``chaser_step`` h and ``start``
    the start position.
    """, checks=(_check_frame, _check_datum, _check_odom_origin, _check_scan), namespace={
    'config': property(_planner_config),
    'body': property(lambda self: BodyParams(**{s.name: getattr(self, s.name)
                                                for s in BODY_SPECS}),
                     doc="the chaser's body and its controller"),
    'chaser_step': property(lambda self: step_per_tick(self.chaser_speed, self.tick_rate),
                            doc='h, the chaser step per tick (chaser_speed / tick_rate), m'),
    'start': property(lambda self: (self.start_x, self.start_y), doc='the start position'),
})


# --- recorded tracks as targets (docs/design.md section 19) -----------------------------------

#: the motion that replays a recorded track (core/track.py), beside the generated MOTIONS
TRACK_MOTION = 'track'
#: every target motion a node or ``chase sim`` offers
TARGET_MOTIONS = MOTIONS + (TRACK_MOTION,)
TRACK_FILE = Spec('track_file', '', 'motion track: the recorded track replayed (GPX, CSV with '
                  'time and latitude/longitude columns, GeoJSON LineString with times, or a '
                  'rosbag2 bag with target/fix or target/pose)', read_only=True,
                  constraints='a readable track file')
TRACK_TIME_SCALE = Spec('track_time_scale', 1.0, 'motion track: recorded seconds replayed per '
                        'second (10: ten times faster)', '', 0.0, 1e6, lo_open=True,
                        read_only=True)
TRACK_START_OFFSET = Spec('track_start_offset', 0.0, 'motion track: the time into the track '
                          'where the replay starts', 's', 0.0, 1e9, read_only=True)
TRACK_END = Spec('track_end', 'hold', 'motion track: after the last fix the target holds '
                 'there, or loops from the first', read_only=True, choices=('hold', 'loop'))
TRACK_SPECS: Tuple[Spec, ...] = (TRACK_FILE, TRACK_TIME_SCALE, TRACK_START_OFFSET, TRACK_END)


def _check_track(self: Any) -> None:
    if self.motion == TRACK_MOTION and not self.track_file:
        s = spec_of(self.SPECS, 'track_file')
        raise s.error(self.track_file, f'motion {TRACK_MOTION} needs a track file')


# --- target emulator ----------------------------------------------------------------------------

#: bounds of a target without a map (or without a map extent to go by), m
DEFAULT_BOUNDS = (-50.0, -50.0, 50.0, 50.0)


def _check_emulator(self: Any) -> None:
    b = self.bounds
    if len(b) != 4 or not (b[0] < b[2] and b[1] < b[3]):
        s = spec_of(self.SPECS, 'bounds')
        raise s.error(b, s.constraints)
    if len(self.waypoints) < 2 or len(self.waypoints) % 2:
        s = spec_of(self.SPECS, 'waypoints')
        raise s.error(self.waypoints, s.constraints)


EMULATOR_SPECS: Tuple[Spec, ...] = (
    Spec('max_speed', 0.5, 'target maximum speed; the maximum step per tick is a = '
         'max_speed / rate', 'm/s', 0.0, 1e3),
    Spec('rate', 10.0, 'target steps per second', 'Hz', 0.1, 1e4),
    SEED,
    _start('x', 'target'), _start('y', 'target'),
    _frame('frame of the published pose and of accepted obstacles'),
    Spec('motion', 'random_walk', 'target motion model', read_only=True,
         choices=TARGET_MOTIONS),
    Spec('bounds', DEFAULT_BOUNDS, "area the target stays in (default: the map scenario's, "
         "else the map's extent plus a margin, else [-50, -50, 50, 50])", 'm', -BIG, BIG,
         read_only=True, constraints='[xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax'),
    Spec('waypoints', (0.0, 0.0), 'waypoints motion: the points visited in turn', 'm',
         -BIG, BIG, read_only=True, constraints='[x0, y0, x1, y1, ...]'),
    Spec('map_file', '', 'GeoJSON obstacle map the target avoids (empty: none); obstacles from '
         'the obstacles topic are added; its scenario member gives the default start and '
         'bounds', constraints='a readable GeoJSON or map_server YAML file'),
    Spec('stop_on_capture', True, 'stop moving while chase/status is CAPTURED'),
    # the Earth: GPS and geographic maps (docs/design.md section 11)
    *GEO_SPECS, GPS_OUTPUT, GPS_NOISE, GPS_STATUS,
    *TRACK_SPECS,
)

EmulatorParams = values_class('EmulatorParams', EMULATOR_SPECS, """
    Validated parameters of the target emulator node (one field per spec of EMULATOR_SPECS).
    """, checks=(_check_frame, _check_emulator, _check_datum, _check_track), namespace={
    'max_step': property(lambda self: step_per_tick(self.max_speed, self.rate),
                         doc='a, the target maximum step per tick (max_speed / rate), m'),
    'start': property(lambda self: (self.start_x, self.start_y), doc='the start position'),
    'waypoint_list': property(lambda self: [(self.waypoints[i], self.waypoints[i + 1])
                                            for i in range(0, len(self.waypoints) - 1, 2)],
                              doc='the waypoints as points'),
})


def chaser_defaults(chaser: Optional[Point]) -> Dict[str, Any]:
    """
    Return the planner's start defaults that a map's scenario gives (explicit values win).

    :param chaser: the scenario's chaser start, or None
    """
    return {} if chaser is None else {'start_x': chaser[0], 'start_y': chaser[1]}


def wait_defaults(map_file: str) -> Dict[str, Any]:
    """
    Return the planner's default of ``wait_for_obstacles`` for its ``map_file`` at start.

    Without a map file the obstacles can only come over the topic, so the planner waits for
    them; with one it plans at once with the map (docs/design.md section 17). An explicit
    value wins.
    """
    return {WAIT_FOR_OBSTACLES.name: not map_file}


def target_defaults(target: Optional[Point], bounds: Optional[Sequence[float]],
                    polygons: Sequence[Any], start: Optional[Point]) -> Dict[str, Any]:
    """
    Return the target emulator's defaults that a map gives (explicit values win).

    The start is the scenario's target; the bounds are the scenario's, else the map's extent
    (with the start) plus a margin (:func:`~chase_planner.core.target.bounds_around`), else
    (a map without obstacles) the default bounds, moved to centre on the start when they do
    not hold it.

    :param target: the scenario's target start, or None
    :param bounds: the scenario's bounds, or None
    :param polygons: the map's obstacles
    :param start: the target start given explicitly, or None
    """
    out: Dict[str, Any] = {}
    if target is not None:
        out.update(start_x=target[0], start_y=target[1])
    where = start or target or (spec_of(EMULATOR_SPECS, 'start_x').default,
                                spec_of(EMULATOR_SPECS, 'start_y').default)
    if bounds is not None:
        out['bounds'] = tuple(bounds)
    elif polygons:
        out['bounds'] = bounds_around(polygons, [where])
    elif not _holds(DEFAULT_BOUNDS, where):
        # no obstacles to go by: the default box's size, centred on the start
        half = 0.5 * (DEFAULT_BOUNDS[2] - DEFAULT_BOUNDS[0])
        out['bounds'] = (where[0] - half, where[1] - half, where[0] + half, where[1] + half)
    return out


def _holds(box: Sequence[float], p: Point) -> bool:
    return box[0] <= p[0] <= box[2] and box[1] <= p[1] <= box[3]


# --- obstacle map -------------------------------------------------------------------------------

# occupancy grids: how grid cells become obstacles (map_server YAML maps and the
# grid topic alike)
GRID_SPECS: Tuple[Spec, ...] = (
    Spec('grid_threshold', 65, 'a grid cell whose value (0..100) is at least this is an obstacle',
         lo=1, hi=100),
    Spec('grid_unknown_is_obstacle', True, 'unknown grid cells (-1) are obstacles (false: free)'),
    Spec('grid_simplify_tolerance', 0.0, 'simplify the grid polygons by this Douglas-Peucker '
         'tolerance (0: exactly the occupied cells); refused for a polygon that would uncover '
         'an occupied cell centre', 'm', 0.0, 100.0),
)

GridOptions = values_class('GridOptions', GRID_SPECS, """
    How occupancy grid cells become obstacle polygons (one field per spec of ``GRID_SPECS``).
    """)

OBSTACLE_MAP_SPECS: Tuple[Spec, ...] = (
    Spec('map_file', '', 'GeoJSON obstacle map to publish (empty: none); a change replaces the '
         'published set', constraints='a readable GeoJSON or map_server YAML file'),
    _frame('frame of the published polygons'),
    # occupancy grids: map_server YAML maps and live grids
    Spec('grid_topic', '', 'nav_msgs/OccupancyGrid topic whose occupied cells are published as '
         'the obstacles (empty: use map_file); each change of the grid replaces the set',
         read_only=True, constraints='a topic name; not together with map_file'),
    # the Earth: GPS and geographic maps (docs/design.md section 11)
    *GEO_SPECS,
) + GRID_SPECS


def _check_grid_source(self: Any) -> None:
    if self.grid_topic and self.map_file:
        raise spec_of(self.SPECS, 'grid_topic').error(
            self.grid_topic, f'and map_file {self.map_file!r} are both set: give one')


ObstacleMapParams = values_class('ObstacleMapParams', OBSTACLE_MAP_SPECS, """
    Validated parameters of the obstacle map node.
    """, checks=(_check_frame, _check_datum, _check_grid_source), namespace={
    'grid': property(lambda self: GridOptions(**{s.name: getattr(self, s.name)
                                                 for s in GRID_SPECS}),
                     doc='how grid cells become obstacles'),
})


# --- recorder -----------------------------------------------------------------------------------

#: relative topic name -> type: the topics of a chase (docs/design.md section 5)
CHASE_TOPICS: Dict[str, str] = {
    'target/pose': 'geometry_msgs/msg/PoseStamped',
    'obstacles': 'geometry_msgs/msg/PolygonInstanceStamped',
    'chaser/pose': 'geometry_msgs/msg/PoseStamped',
    'chaser/cmd_pose': 'geometry_msgs/msg/PoseStamped',
    'chaser/path': 'nav_msgs/msg/Path',
    'chase/status': 'std_msgs/msg/String',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    'chase/markers': 'visualization_msgs/msg/MarkerArray',
    'chase/params': 'std_msgs/msg/String',
    # the viewers' topics (docs/design.md section 15)
    'chase/obstacle_markers': 'visualization_msgs/msg/MarkerArray',
    'chase/distance': 'std_msgs/msg/Float64',
    # the Earth: GPS fixes and the datum (docs/design.md section 11)
    'target/fix': 'sensor_msgs/msg/NavSatFix',
    'chaser/fix': 'sensor_msgs/msg/NavSatFix',
    'chaser/cmd_fix': 'sensor_msgs/msg/NavSatFix',
    'map/datum': 'sensor_msgs/msg/NavSatFix',
    # the target filter (docs/design.md section 13)
    'target/estimate': 'nav_msgs/msg/Odometry',
    'target/predicted': 'nav_msgs/msg/Path',
    # the body (docs/design.md section 18.5): the default TwistStamped (cmd_vel_stamped true)
    'cmd_vel': 'geometry_msgs/msg/TwistStamped',
    'odom': 'nav_msgs/msg/Odometry',
}


def _check_topics(self: Any) -> None:
    s = spec_of(self.SPECS, 'topics')
    if not self.topics:
        raise s.error(self.topics, 'is empty: name at least one topic')
    if len(set(self.topics)) != len(self.topics):
        raise s.error(self.topics, 'names a topic twice')


RECORDER_SPECS: Tuple[Spec, ...] = (
    Spec('topics', tuple(CHASE_TOPICS), 'topics to record (relative names are resolved in the '
         "node's namespace)", read_only=True, constraints='topic names, each once'),
    Spec('output', '', 'bag directory to create (empty: bags/<UTC date-time>)',
         read_only=True, constraints='a directory that does not exist yet'),
    Spec('flush_interval', 0.5, 'time between flushes of the bag to disk', 's', 0.05, 10.0,
         read_only=True),
)

RecorderParams = values_class('RecorderParams', RECORDER_SPECS, """
    Validated parameters of the recorder node.
    """, checks=(_check_topics,))


# --- fleets (docs/design.md section 14) --------------------------------------------------------

class Spare(str, enum.Enum):
    """What a chaser without a target of its own does (more chasers than targets)."""

    JOIN = 'join'
    HOLD = 'hold'

    def __str__(self) -> str:
        return self.value


CHASERS = Spec('chasers', 1, 'number of chasers (K)', lo=1, hi=1000, read_only=True)
TARGETS = Spec('targets', 1, 'number of targets (M)', lo=1, hi=1000, read_only=True)
SPARE = Spec('spare', Spare.JOIN.value, 'a chaser without a target of its own joins the '
             'nearest chase (join) or holds (hold)', choices=tuple(s.value for s in Spare))
ASSIGN_MARGIN = Spec('assign_margin', 0.1, 'assignment hysteresis: the previous assignment is '
                     'kept while its total cost is at most (1 + margin) times the optimum',
                     lo=0.0, hi=100.0)
ASSIGN_EVERY = Spec('assign_every', 5, 'ticks between assignments (also at once when a target '
                    'is captured, lost or appears)', 'ticks', lo=1, hi=1000000)
#: the parameters of a fleet's assignment, in ``chase sim`` (and the fleet node)
FLEET_SIM_SPECS: Tuple[Spec, ...] = (CHASERS, TARGETS, SPARE, ASSIGN_MARGIN, ASSIGN_EVERY)


#: the least heartbeat_timeout, in tick periods: a member holds after half of it, and the
#: assigner's heartbeat goes out on its ticks (docs/design.md section 14.8)
HEARTBEAT_TICKS = 10


def _check_fleet(self: Any) -> None:
    _check_frame(self)
    for name in ('chaser_starts', 'target_starts'):
        v = getattr(self, name)
        if len(v) % 2:
            s = spec_of(self.SPECS, name)
            raise s.error(v, s.constraints)
    b = self.bounds
    if len(b) != 4 or not (b[0] < b[2] and b[1] < b[3]):
        s = spec_of(self.SPECS, 'bounds')
        raise s.error(b, s.constraints)
    if self.heartbeat_timeout * self.tick_rate < HEARTBEAT_TICKS:
        s = spec_of(self.SPECS, 'heartbeat_timeout')
        raise s.error(self.heartbeat_timeout, f'must be at least {HEARTBEAT_TICKS} tick periods '
                      f'({HEARTBEAT_TICKS} / tick_rate = {HEARTBEAT_TICKS / self.tick_rate:g} s)')
    if self.role == 'assigner' and self.fleet_chasers and (
            self.fleet_chasers < self.first_chaser + self.chasers):
        s = spec_of(self.SPECS, 'fleet_chasers')
        raise s.error(self.fleet_chasers, 'must be 0 or at least first_chaser + chasers')


#: the fleet node's parameters: the planner's planning ones, the fleet's, the emulated targets'
FLEET_SPECS: Tuple[Spec, ...] = (
    METHOD, CHASER_SPEED, TICK_RATE, CAPTURE_RADIUS, PENDULUM_THRESHOLD, ROBOT_RADIUS,
    TARGET_TIMEOUT, _frame('frame of every pose, path and obstacle'), REACHABILITY_GUARD,
    MAP_FILE, GRID_RESOLUTION,
    Spec('chasers', 2, 'chasers this process hosts (namespaces chaser_<first_chaser + i>)',
         lo=1, hi=1000, read_only=True),
    Spec('first_chaser', 0, "index of this process's first chaser in the fleet", lo=0,
         hi=1000000, read_only=True),
    Spec('targets', 1, 'targets of the fleet (namespaces target_0 .. target_<targets - 1>)',
         lo=1, hi=1000, read_only=True),
    Spec('emulate_targets', True, 'this process moves the targets and publishes their '
         'target/pose (false: it subscribes to them)', read_only=True),
    Spec('role', 'assigner', 'assigner: this process assigns the whole fleet and publishes '
         'fleet/assignment; member: it follows fleet/assignment', read_only=True,
         choices=('assigner', 'member')),
    Spec('fleet_chasers', 0, 'assigner: chasers of the whole fleet, those of other processes '
         "heard on chaser_<k>/chaser/cmd_pose (0: only this process's)", lo=0, hi=1000000,
         read_only=True),
    SPARE, ASSIGN_MARGIN, ASSIGN_EVERY,
    Spec('heartbeat_timeout', 2.0, 'assigner: a chaser of another process not heard on its '
         'cmd_pose for this long is lost and its target reassigned; member: with no '
         'fleet/assignment heard for half of it, every chaser holds (the same value in every '
         'process of a fleet)', 's', 0.0, 3600.0, lo_open=True, read_only=True,
         constraints='at least 10 tick periods (10 / tick_rate)'),
    Spec('chaser_starts', (0.0, 0.0), 'starts of the first chasers [x0, y0, x1, y1, ...]; '
         'the others start at seeded random free points within bounds', 'm', -BIG, BIG,
         read_only=True, constraints='[x0, y0, x1, y1, ...]'),
    Spec('target_starts', (10.0, 5.0), 'starts of the first emulated targets [x0, y0, ...]; '
         'the others start at seeded random free points within bounds', 'm', -BIG, BIG,
         read_only=True, constraints='[x0, y0, x1, y1, ...]'),
    Spec('max_speed', 0.5, 'emulated targets: maximum speed; a = max_speed / tick_rate', 'm/s',
         0.0, 1e3),
    Spec('motion', 'random_walk', 'emulated targets: motion model (an evader flees from '
         'its nearest chaser; track: each target replays track_file, target j from '
         'track_start_offset + j / targets of the track)', read_only=True,
         choices=TARGET_MOTIONS),
    Spec('bounds', DEFAULT_BOUNDS, 'area the emulated targets stay in and random starts are '
         'drawn from', 'm', -BIG, BIG, read_only=True,
         constraints='[xmin, ymin, xmax, ymax] with xmin < xmax, ymin < ymax'),
    SEED,
) + TRACK_SPECS + INTERCEPT_SPECS + (  # the tracks (section 19), the aim and filters (13)
) + BODY_SPECS + CMD_VEL_SPECS  # every chaser's body, cmd_vel and odom (sections 18.8, 24)


def _check_fleet_odom(self: Any) -> None:
    """Refuse odometry for a holonomic fleet (docs/design.md section 24)."""
    if self.odom_feedback and self.kinematics == Kinematics.HOLONOMIC.value:
        raise spec_of(self.SPECS, 'odom_feedback').error(
            True, 'the fleet takes odometry for diff_drive or ackermann chasers only (a '
            "holonomic chaser's position is the fleet's own)")


FleetParams = values_class('FleetParams', FLEET_SPECS, """
    Validated parameters of the fleet node (one field per spec of ``FLEET_SPECS``).

    ``config`` is the core's :class:`PlannerConfig` every chaser uses, ``chaser_step`` h and
    ``max_step`` a.
    """, checks=(_check_fleet, _check_track, _check_odom_origin, _check_fleet_odom), namespace={
    'config': property(_planner_config),
    'chaser_step': property(lambda self: step_per_tick(self.chaser_speed, self.tick_rate),
                            doc='h, the chaser step per tick (chaser_speed / tick_rate), m'),
    'max_step': property(lambda self: step_per_tick(self.max_speed, self.tick_rate),
                         doc="a, the targets' largest step per tick, m"),
    'body': property(lambda self: BodyParams(**{s.name: getattr(self, s.name)
                                                for s in BODY_SPECS}),
                     doc="every chaser's body and its controller"),
})
