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
The obstacle_map node: publishes a map's obstacles on ``obstacles``.

One PolygonInstanceStamped per hole-free piece (a polygon with holes is cut into pieces whose
union is the polygon), reliable and transient local with a depth of at least the piece count,
so a planner that starts later still receives every obstacle. A new ``map_file`` at run time
replaces the set: ids of the old set that the new one lacks are removed with empty polygons.

The map is a GeoJSON file, a map_server YAML (its occupied cells, ``chase_planner.core.grid``),
or, with ``grid_topic``, a live ``nav_msgs/OccupancyGrid``: each grid that differs from the
last one replaces the set; an identical grid publishes nothing, and nothing runs while the grid
is still. A bad grid gets one warning and the last good set stays.
"""

import math
import sys
from typing import Any, Dict, List, Optional, Tuple

from chase_planner.core.grid import Grid, GridError, vertex_count
from chase_planner.core.obstacles import obstacle_pieces
from chase_planner.core.params import GridOptions, OBSTACLE_MAP_SPECS, ObstacleMapParams
from chase_planner.errors import MapError
from chase_planner.io.nav2_map import convert
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from chase_planner.ros.params import datum_of, load_map_param, ParameterSet
from chase_planner.ros.spin import spin_node
from geometry_msgs.msg import PolygonInstanceStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.node import Node
from shapely.geometry import Polygon


def load_pieces(path: str, crs: str = '', frame: Any = None,
                grid: Optional[GridOptions] = None) -> List[Tuple[int, Polygon]]:
    """
    Return the ``(id, hole-free piece)`` list of a map file ('' gives none).

    :param path: the GeoJSON file or map_server YAML
    :param crs: the ``map_crs`` parameter
    :param frame: the map frame (a LocalFrame) a geographic map is projected into
    :param grid: how a YAML map's cells become obstacles
    :raises ParamError: the file cannot be read or is not a valid map (one line)
    """
    return obstacle_pieces(f.polygons for f in load_map_param(path, crs, frame, grid).features)


def grid_of_msg(msg: Any) -> Grid:
    """
    Return the checked grid of a ``nav_msgs/OccupancyGrid`` (the origin's yaw from its quaternion).

    :raises GridError: data length not width x height, resolution not > 0, origin not finite
    """
    info = msg.info
    o = info.origin
    q = o.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    if not all(math.isfinite(v) for v in (q.x, q.y, q.z, q.w)):
        yaw = math.nan
    data = msg.data
    values = data.tobytes() if hasattr(data, 'tobytes') else bytes(
        v & 0xFF for v in data)
    return Grid.of(values, int(info.width), int(info.height), float(info.resolution),
                   (o.position.x, o.position.y, yaw))


def grid_pieces(grid: Grid, options: GridOptions) -> Tuple[List[Tuple[int, Polygon]], str]:
    """
    Return the ``(id, hole-free piece)`` list of a grid and what it became, in words.

    :raises MapError: the obstacle pipeline rejected a polygon
    """
    result = convert(grid, options, 'grid')
    words = (f'{grid.width} x {grid.height} cells, {result.occupied} occupied: '
             f'{len(result.polygons)} polygon(s) with {result.vertices} vertices')
    return obstacle_pieces([p] for p in result.polygons), words


class ObstacleMapNode(Node):
    """
    Publish the obstacles of ``map_file``.

    :param node_name: node name
    :param kwargs: passed to :class:`rclpy.node.Node`
    :raises ParamError: a parameter value or the map cannot be used
    """

    def __init__(self, node_name: str = 'obstacle_map', **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        try:
            self._params = ParameterSet(self, OBSTACLE_MAP_SPECS, ObstacleMapParams,
                                        check=self._check_params, on_change=self._on_params)
            p = self._params.value
            data = load_map_param(p.map_file, p.map_crs, datum_of(p), p.grid)
            #: the map frame on the Earth: the datum, else the first geographic map's centre
            self.frame = datum_of(p) or (data.geo.frame if data.geo else None)
            pieces = obstacle_pieces(f.polygons for f in data.features)
        except BaseException:
            self.destroy_node()
            raise
        self._pending: Optional[Tuple[Any, List[Tuple[int, Polygon]]]] = None
        self._published: Dict[int, Polygon] = {}
        self._grid: Optional[Grid] = None
        #: what the last grid became (polygons, vertices), for the log and the tests
        self.summary = ''
        self.counts = {'sets': 0, 'grids': 0, 'bad_grids': 0}
        self._depth = max(qos.OBSTACLE_DEPTH, len(pieces))
        self._pub = self.create_publisher(PolygonInstanceStamped, 'obstacles',
                                          qos.obstacles_qos(self._depth))
        if p.grid_topic:
            self.create_subscription(OccupancyGrid, p.grid_topic, self._on_grid, qos.GRID_QOS)
            self.get_logger().info(f'waiting for the occupancy grid on {p.grid_topic}')
        else:
            self._publish_set(pieces)

    @property
    def published(self) -> Dict[int, Polygon]:
        """Return id -> piece of the set now published."""
        return dict(self._published)

    @staticmethod
    def _source(p: ObstacleMapParams) -> Any:
        return (p.map_file, p.map_crs, p.grid)

    def _load(self, p: ObstacleMapParams) -> List[Tuple[int, Polygon]]:
        if not p.grid_topic:
            return load_pieces(p.map_file, p.map_crs, self.frame, p.grid)
        if self._grid is None:
            return []
        try:
            return grid_pieces(self._grid, p.grid)[0]
        except MapError as exc:
            raise ValueError(str(exc)) from None

    def _check_params(self, old: ObstacleMapParams, new: ObstacleMapParams) -> Optional[str]:
        if self._source(new) != self._source(old):
            try:
                self._pending = (self._source(new), self._load(new))
            except ValueError as exc:
                return str(exc)
        return None

    def _on_params(self, old: ObstacleMapParams, new: ObstacleMapParams) -> None:
        if self._source(new) == self._source(old):
            return
        if self._pending is not None and self._pending[0] == self._source(new):
            pieces = self._pending[1]
        else:
            pieces = self._load(new)
        self._pending = None
        if new.grid_topic and self._grid is None:
            return
        self._publish_set(pieces)

    def _on_grid(self, msg: OccupancyGrid) -> None:
        """Replace the set by the obstacles of a new grid (an identical one changes nothing)."""
        self.counts['grids'] += 1
        topic = self._params.value.grid_topic
        try:
            grid = grid_of_msg(msg)
            if self._grid is not None and grid.same_as(self._grid):
                return
            pieces, words = grid_pieces(grid, self._params.value.grid)
        except (GridError, MapError) as exc:
            self.counts['bad_grids'] += 1
            self.get_logger().warning(f'{topic}: grid rejected: {exc}; keeping the last good '
                                      'obstacle set')
            return
        self._grid = grid
        self.summary = words
        self._publish_set(pieces, f'{topic} ({words})')

    def _publish_set(self, pieces: List[Tuple[int, Polygon]],
                     source: Optional[str] = None) -> None:
        frame = self._params.value.frame_id
        stamp = self.get_clock().now().to_msg()
        new = dict(pieces)
        for oid in sorted(set(self._published) - set(new)):
            self._pub.publish(conv.obstacle_msg(oid, None, frame, stamp))
        if len(new) > self._depth:
            # the history must hold the whole new set for late joiners
            self.destroy_publisher(self._pub)
            self._depth = len(new)
            self._pub = self.create_publisher(PolygonInstanceStamped, 'obstacles',
                                              qos.obstacles_qos(self._depth))
        for oid, piece in pieces:
            self._pub.publish(conv.obstacle_msg(oid, piece, frame, stamp))
        self._published = new
        self.counts['sets'] += 1
        vertices = vertex_count([piece for _, piece in pieces])
        self.get_logger().info(f'published {len(new)} obstacle(s), {vertices} vertices, from '
                               f'{source or self._params.value.map_file or "(no map)"}')


def main(args: Optional[List[str]] = None) -> int:
    """Run the obstacle_map node until shut down; exit code 2 for a bad parameter."""
    return spin_node(ObstacleMapNode, 'obstacle_map', args)


if __name__ == '__main__':
    sys.exit(main())
