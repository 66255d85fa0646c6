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

"""Hypothesis strategies shared by the property tests: random concave, overlapping worlds."""

import math

from chase_planner.core.world import World
from hypothesis import strategies as st
from shapely.affinity import rotate, translate
from shapely.geometry import box, Polygon

coord = st.floats(-8, 8, allow_nan=False, allow_infinity=False)


@st.composite
def obstacle(draw):
    """Draw a box, an L, a U or a star-shaped polygon, rotated and placed anywhere."""
    w, h = draw(st.floats(0.3, 5)), draw(st.floats(0.3, 5))
    kind = draw(st.sampled_from(['box', 'L', 'U', 'star']))
    if kind == 'box':
        p = box(0, 0, w, h)
    elif kind == 'L':
        p = Polygon([(0, 0), (w, 0), (w, h / 3), (w / 3, h / 3), (w / 3, h), (0, h)])
    elif kind == 'U':
        p = Polygon([(0, 0), (w, 0), (w, h), (2 * w / 3, h), (2 * w / 3, h / 4),
                     (w / 3, h / 4), (w / 3, h), (0, h)])
    else:
        n = draw(st.integers(5, 9))
        radii = [draw(st.floats(0.3, 2.5)) for _ in range(n)]
        p = Polygon([(r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n))
                     for k, r in enumerate(radii)])
    p = rotate(p, draw(st.floats(0, 180)), origin='centroid')
    return translate(p, draw(coord), draw(coord))


@st.composite
def scenario(draw, free_target: bool = True):
    """
    Draw obstacles, a robot radius, the World, a free chaser start and a target start.

    :param free_target: keep the target out of the (un-inflated) obstacles; False lets it start
        inside one, which the planner reports as ``target_in_obstacle``
    """
    polys = draw(st.lists(obstacle(), min_size=1, max_size=7))
    radius = draw(st.sampled_from([0.0, 0.0, 0.15]))
    world = World(polys, robot_radius=radius)
    chaser = draw(st.tuples(coord, coord).filter(world.is_free))
    points = st.tuples(coord, coord)
    target = draw(points.filter(World(polys).is_free) if free_target else points)
    return polys, radius, world, chaser, target
