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
The obstacle_map node: publishes a GeoJSON map's obstacles on ``obstacles``.

One PolygonInstanceStamped per hole-free piece (a polygon with holes is cut into pieces whose
union is the polygon), reliable and transient local with a depth of at least the piece count,
so a planner that starts later still receives every obstacle. A new ``map_file`` at run time
replaces the set: ids of the old set that the new one lacks are removed with empty polygons.
"""

import sys
from typing import Any, Dict, List, Optional, Tuple

from chase_planner.core.obstacles import obstacle_pieces
from chase_planner.core.params import OBSTACLE_MAP_SPECS, ObstacleMapParams
from chase_planner.ros import conversions as conv
from chase_planner.ros import qos
from chase_planner.ros.params import datum_of, load_map_param, ParameterSet
from chase_planner.ros.spin import spin_node
from geometry_msgs.msg import PolygonInstanceStamped
from rclpy.node import Node
from shapely.geometry import Polygon


def load_pieces(path: str, crs: str = '', frame: Any = None) -> List[Tuple[int, Polygon]]:
    """
    Return the ``(id, hole-free piece)`` list of a map file ('' gives none).

    :param path: the GeoJSON file
    :param crs: the ``map_crs`` parameter
    :param frame: the map frame (a LocalFrame) a geographic map is projected into
    :raises ParamError: the file cannot be read or is not a valid map (one line)
    """
    return obstacle_pieces(f.polygons for f in load_map_param(path, crs, frame).features)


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
            data = load_map_param(p.map_file, p.map_crs, datum_of(p))
            #: the map frame on the Earth: the datum, else the first geographic map's centre
            self.frame = datum_of(p) or (data.geo.frame if data.geo else None)
            pieces = obstacle_pieces(f.polygons for f in data.features)
        except BaseException:
            self.destroy_node()
            raise
        self._pending: Optional[Tuple[str, List[Tuple[int, Polygon]]]] = None
        self._published: Dict[int, Polygon] = {}
        self._depth = max(qos.OBSTACLE_DEPTH, len(pieces))
        self._pub = self.create_publisher(PolygonInstanceStamped, 'obstacles',
                                          qos.obstacles_qos(self._depth))
        self._publish_set(pieces)

    @property
    def published(self) -> Dict[int, Polygon]:
        """Return id -> piece of the set now published."""
        return dict(self._published)

    def _check_params(self, old: ObstacleMapParams, new: ObstacleMapParams) -> Optional[str]:
        if new.map_file != old.map_file:
            try:
                self._pending = (new.map_file, load_pieces(new.map_file, new.map_crs,
                                                           self.frame))
            except ValueError as exc:
                return str(exc)
        return None

    def _on_params(self, old: ObstacleMapParams, new: ObstacleMapParams) -> None:
        if new.map_file == old.map_file:
            return
        if self._pending is not None and self._pending[0] == new.map_file:
            pieces = self._pending[1]
        else:
            pieces = load_pieces(new.map_file, new.map_crs, self.frame)
        self._pending = None
        self._publish_set(pieces)

    def _publish_set(self, pieces: List[Tuple[int, Polygon]]) -> None:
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
        self.get_logger().info(f'published {len(new)} obstacle(s) from '
                               f'{self._params.value.map_file or "(no map)"}')


def main(args: Optional[List[str]] = None) -> int:
    """Run the obstacle_map node until shut down; exit code 2 for a bad parameter."""
    return spin_node(ObstacleMapNode, 'obstacle_map', args)


if __name__ == '__main__':
    sys.exit(main())
