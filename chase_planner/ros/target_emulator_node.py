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
The target_emulator node: moves a target with the core's motion models, publishes its pose.

The step per tick is ``max_speed / rate``. With ``map_file``, the map's scenario member gives the
default start and bounds (explicit parameters win); a map without one bounds the target by its
extent plus a margin. The target avoids the obstacles of ``map_file`` and
of the ``obstacles`` topic, stays inside ``bounds`` and, with ``stop_on_capture``, stands still
while ``chase/status`` says CAPTURED (it keeps publishing its pose so the planner does not lose
it). With ``motion: evader`` it subscribes to ``chaser/cmd_pose`` (the planner's command, where
the chaser will be) and flees from the latest one (docs/design.md section 13). With
``motion: track`` it replays ``track_file``, a recorded track (docs/design.md section 19), at
``track_time_scale`` from ``track_start_offset``, holding or looping at its end; a geographic
track is projected about the datum (``datum_latitude`` / ``datum_longitude``, else the
geographic map's, else the centre of the track), and ``track_inside_ticks`` counts the ticks
its target spent inside an obstacle (it is replayed there all the same).
"""

import sys
from typing import Any, Dict, List, Optional

from chase_planner.core.geometry import Point
from chase_planner.core.motions import make_motion, square_circuit
from chase_planner.core.obstacles import ObstacleStore
from chase_planner.core.params import (EMULATOR_SPECS, EmulatorParams, GpsOutput, spec_of,
                                       target_defaults, TRACK_MOTION)
from chase_planner.core.status import Status
from chase_planner.core.target import Motion
from chase_planner.core.track import fixes_inside, TrackMotion
from chase_planner.core.world import World
from chase_planner.io.maps import MapData
from chase_planner.io.tracks import track_motions, TrackError
from chase_planner.ros import conversions as conv
from chase_planner.ros import gps, qos
from chase_planner.ros.params import (datum_of, load_map_param, override, ParamError,
                                      ParameterSet)
from chase_planner.ros.spin import spin_node
from chase_planner.ros.world_builder import WorldBuilder
from geometry_msgs.msg import PolygonInstanceStamped, PoseStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import String

#: the parameters declared before the map is loaded (the map's projection depends on them)
FIRST = ('map_file', 'map_crs', 'datum_latitude', 'datum_longitude')


class TargetEmulatorNode(Node):
    """
    Publish a moving target on ``target/pose``.

    :param node_name: node name
    :param kwargs: passed to :class:`rclpy.node.Node`
    :raises ParamError: a parameter value or the map cannot be used
    """

    def __init__(self, node_name: str = 'target_emulator', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        self._map = MapData(())
        try:
            self._params = ParameterSet(self, EMULATOR_SPECS, EmulatorParams,
                                        check=self._check_params, on_change=self._on_params,
                                        defaults=self._map_defaults, first=FIRST)
            p = self._params.value
            self._frame = datum_of(p) or (self._map.geo.frame if self._map.geo else None)
            store = ObstacleStore()
            store.set_map(self._map.polygons())
            self._obstacle_count = len(store)
            self._motion: Motion
            if p.motion == TRACK_MOTION:
                self._motion = self._track(p, World(store.polygons()))
            if p.output != GpsOutput.POSE and self._frame is None:
                raise ParamError(f"parameter 'output' = {p.output!r}: publishing target/fix "
                                 'needs a datum: set datum_latitude and datum_longitude, or '
                                 'use a geographic map_file')
            try:
                if p.motion != TRACK_MOTION:
                    self._motion = make_motion(
                        p.motion, start=p.start, max_step=p.max_step,
                        world=World(store.polygons()), bounds=p.bounds, seed=p.seed,
                        waypoints=self._waypoints(p))
            except ValueError as exc:
                raise ParamError(f'target motion {p.motion!r} from {p.start}: {exc}') from None
            # obstacle updates are applied and Worlds built on a worker thread, as the
            # planner's: a burst of messages (a new occupancy grid) costs the ticks nothing
            self._builder = WorldBuilder(store, 0.0)
        except BaseException:
            self.destroy_node()
            raise
        self._pending_map = None
        self._captured = False
        self._yaw = 0.0
        self.rejected_obstacles = 0
        #: ticks run so far
        self.steps = 0
        self._msg = PoseStamped()
        self._pub = (self.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
                     if p.output != GpsOutput.FIX else None)
        self._fix = NavSatFix()
        self._fix_pub = (self.create_publisher(NavSatFix, 'target/fix', qos.TARGET_PUB_QOS)
                         if p.output != GpsOutput.POSE else None)
        self._noise = np.random.default_rng([p.seed, 10])  # a stream of its own: same walk
        self.create_subscription(PolygonInstanceStamped, 'obstacles', self._on_obstacle,
                                 qos.obstacles_qos())
        self.create_subscription(String, 'chase/status', self._on_status, qos.STATUS_QOS)
        self.rejected_chaser_poses = 0
        if p.motion == 'evader':      # the evader flees from the chaser's command
            self.create_subscription(PoseStamped, 'chaser/cmd_pose', self._on_chaser,
                                     qos.CMD_QOS)
        self._timer = self.create_timer(1.0 / p.rate, self._on_tick)
        if isinstance(self._motion, TrackMotion):
            t = self._motion.track
            self.get_logger().info(
                f'replaying the track {p.track_file} ({len(t)} fixes over {t.duration:g} s) at '
                f'{p.track_time_scale:g}x from {p.track_start_offset:g} s, {p.track_end} at its '
                f'end, at {p.rate:g} Hz; {self.track_fixes_inside} of its fixes inside the '
                f'{self._obstacle_count} map obstacle(s), frame {p.frame_id!r}')
            return
        self.get_logger().info(
            f'moving the target ({p.motion}) from {p.start} at {p.rate:g} Hz, step <= '
            f'{p.max_step:g} m, within {list(p.bounds)}, {self._obstacle_count} map obstacle(s), '
            f'frame {p.frame_id!r}')

    def _track(self, p: EmulatorParams, world: World) -> TrackMotion:
        """Load ``track_file`` into the replay; a geographic track without a datum sets it."""
        try:
            motions, frame, rec = track_motions(p.track_file, self._frame, 1.0 / p.rate,
                                                p.track_time_scale, p.track_start_offset,
                                                p.track_end, world)
        except TrackError as exc:
            raise ParamError(f"parameter 'track_file' = {p.track_file!r}: {exc}") from None
        self._frame = frame
        self.track_fixes_inside = fixes_inside(motions[0].track, world)
        return motions[0]

    @property
    def track_inside_ticks(self) -> int:
        """Return the ticks a replayed track's target spent inside an obstacle (else 0)."""
        return getattr(self._motion, 'inside_ticks', 0)

    @property
    def params(self) -> EmulatorParams:
        """Return the current parameters."""
        return self._params.value

    @property
    def motion(self) -> Motion:
        """Return the core motion model this node drives."""
        return self._motion

    @property
    def captured(self) -> bool:
        """Return True while the last chase/status word was CAPTURED."""
        return self._captured

    @property
    def position(self) -> Point:
        """Return the target position."""
        return self._motion.position

    def _map_defaults(self, values: Dict[str, Any]) -> Dict[str, Any]:
        """Load ``map_file``; its scenario (else its extent) gives the default start and bounds."""
        self._map = load_map_param(values['map_file'], values['map_crs'], datum_of(values))
        scenario = self._map.scenario
        x, y = override(self, 'start_x'), override(self, 'start_y')
        start = (x, y) if x is not None and y is not None else None
        return target_defaults(scenario.target if scenario else None,
                               scenario.bounds if scenario else None,
                               self._map.polygons(), start)

    def _check_params(self, old: EmulatorParams, new: EmulatorParams) -> Optional[str]:
        if new.map_file != old.map_file:
            try:
                self._pending_map = (new.map_file, load_map_param(new.map_file, new.map_crs,
                                                                  self._frame))
            except ParamError as exc:
                return str(exc)
        return None

    def _on_params(self, old: EmulatorParams, new: EmulatorParams) -> None:
        if new.map_file != old.map_file:
            pending, self._pending_map = self._pending_map, None
            data = (pending[1] if pending is not None and pending[0] == new.map_file
                    else load_map_param(new.map_file, new.map_crs, self._frame))
            self._builder.set_map(data.polygons())
        if hasattr(self._motion, 'max_step'):
            self._motion.max_step = new.max_step
        if isinstance(self._motion, TrackMotion):
            self._motion.dt = 1.0 / new.rate
        if new.rate != old.rate:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(1.0 / new.rate, self._on_tick)

    def _on_obstacle(self, msg: PolygonInstanceStamped) -> None:
        try:
            oid, points = conv.obstacle_points(msg, self.params.frame_id)
        except conv.BadInput as exc:
            self.rejected_obstacles += 1
            self.get_logger().warning(f'{exc}; keeping the last valid obstacle set')
            return
        self._builder.apply(oid, points)  # checked, repaired and built off the tick path

    def _update_world(self) -> None:
        """Move the target in the World the builder finished; log what the updates did."""
        for update in self._builder.take():
            for event in update.events:
                if event.kind == 'rejected':
                    self.rejected_obstacles += 1
                event.log(self.get_logger())
            if update.world is not None:
                self._motion.set_world(update.world)

    @property
    def obstacles_settled(self) -> bool:
        """Return True when every obstacle update received is in the World the target uses."""
        return self._builder.idle

    def destroy_node(self) -> None:
        """Stop the World builder, then destroy the node."""
        builder = getattr(self, '_builder', None)
        if builder is not None:
            builder.close()
        super().destroy_node()

    @staticmethod
    def _waypoints(p: EmulatorParams) -> List[Point]:
        """Return the waypoints; a patrol with the default ones takes the square circuit."""
        if p.motion == 'patrol' and p.waypoints == spec_of(EMULATOR_SPECS, 'waypoints').default:
            return list(square_circuit(p.start, p.bounds, p.seed))
        return p.waypoint_list

    def _on_chaser(self, msg: PoseStamped) -> None:
        try:
            self._motion.set_chaser(conv.point_from_pose(msg, self.params.frame_id,
                                                         'chaser command'))
        except conv.BadInput as exc:
            self.rejected_chaser_poses += 1
            self.get_logger().warning(str(exc), throttle_duration_sec=1.0)

    def _on_status(self, msg: String) -> None:
        self._captured = msg.data == Status.CAPTURED

    def _on_tick(self) -> None:
        self.steps += 1
        self._update_world()
        before = self._motion.position
        if not (self.params.stop_on_capture and self._captured):
            try:
                self._motion.step()
            except Exception as exc:  # noqa: B902  (a failing step must not stop the node)
                self.get_logger().error(f'target step failed, target stays: {exc!r}',
                                        throttle_duration_sec=1.0)
        after = self._motion.position
        self._yaw = conv.heading((before, after), self._yaw)
        stamp = self.get_clock().now().to_msg()
        if self._pub is not None:
            self._pub.publish(conv.fill_pose_stamped(self._msg, after, self._yaw,
                                                     self.params.frame_id, stamp))
        if self._fix_pub is not None:
            sigma = self.params.gps_noise
            noisy = after if sigma == 0.0 else tuple(np.asarray(after)
                                                     + self._noise.normal(0.0, sigma, 2))
            self._fix_pub.publish(gps.fill_fix(self._fix, self._frame, noisy, stamp,
                                               self.params.frame_id, self.params.gps_status,
                                               sigma * sigma))

    @property
    def frame(self):
        """Return the map frame on the Earth (a LocalFrame), or None without a datum."""
        return self._frame


def main(args: Optional[List[str]] = None) -> int:
    """Run the target_emulator node until shut down; exit code 2 for a bad parameter."""
    return spin_node(TargetEmulatorNode, 'target_emulator', args)


if __name__ == '__main__':
    sys.exit(main())
