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
The random worlds of the reliability suite and its oracle of free space.

:func:`random_world` draws one world of a kind (:data:`KINDS`); :class:`FreeRegions` splits
free space into its connected parts with shapely alone, independently of the World.
"""

import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
import shapely
from shapely.affinity import rotate, translate
from shapely.geometry import box, Point as ShPoint, Polygon
from shapely.ops import unary_union

__all__ = ['ARENA', 'FreeRegions', 'KINDS', 'PART_TOL', 'random_world']


#: the kinds of random worlds
KINDS = ('convex', 'star', 'overlapping', 'walls', 'u_c', 'gaps', 'enclosure')
#: the square targets and chasers live in, metres
ARENA = 12.0
#: distance within which a point belongs to a free part (the oracle), metres
PART_TOL = 1e-7


# --- random worlds -------------------------------------------------------------------------------

def _convex(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    pts = rng.uniform(-size, size, (int(rng.integers(5, 12)), 2)) + np.asarray(c)
    return shapely.convex_hull(shapely.multipoints(pts))


def _star(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    k = int(rng.integers(4, 9))
    ang = np.linspace(0.0, 2 * math.pi, 2 * k, endpoint=False) + rng.uniform(0, math.pi)
    rad = np.where(np.arange(2 * k) % 2 == 0, size, size * rng.uniform(0.2, 0.5))
    return Polygon(np.c_[c[0] + rad * np.cos(ang), c[1] + rad * np.sin(ang)])


def _wall(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    length, thick = rng.uniform(2.0, 3.5) * size, rng.uniform(0.1, 0.5)
    w = box(-length / 2, -thick / 2, length / 2, thick / 2)
    return translate(rotate(w, float(rng.uniform(0, 180))), *c)


def _u_c(rng: np.random.Generator, c: Tuple[float, float], size: float) -> Polygon:
    t = rng.uniform(0.15, 0.5)
    outer = box(-size, -size, size, size)
    inner = box(-size + t, -size + t, size - t, size + 1.0)      # open on top: a U
    shape = outer.difference(inner)
    return translate(rotate(shape, float(rng.choice([0, 90, 180, 270]) + rng.uniform(-20, 20))),
                     *c)


def _gap_pair(rng: np.random.Generator, c: Tuple[float, float], h: float) -> List[Polygon]:
    """Two blocks whose gap is 1 to 3 chaser steps wide."""
    gap = rng.uniform(1.0, 3.0) * h
    a = box(-3.0, -1.0, -gap / 2, 1.0)
    b = box(gap / 2, -1.0, 3.0, 1.0)
    ang = float(rng.uniform(0, 180))
    return [translate(rotate(p, ang, origin=(0, 0)), *c) for p in (a, b)]


def _enclosure(rng: np.random.Generator, c: Tuple[float, float], h: float) -> List[Polygon]:
    """Return a room with walls 0.2-1 m thick; half of them with a door 1 to 3 steps wide."""
    w, hh, t = rng.uniform(3, 7), rng.uniform(3, 7), rng.uniform(0.2, 1.0)
    room = box(-w, -hh, w, hh).difference(box(-w + t, -hh + t, w - t, hh - t))
    if rng.random() < 0.5:
        door = rng.uniform(1.0, 3.0) * h
        room = room.difference(box(-door / 2, -hh - 1, door / 2, -hh + t + 1e-3))
    room = rotate(room, float(rng.uniform(-30, 30)))
    return [translate(p, *c) for p in getattr(room, 'geoms', [room])]


def random_world(seed: int, kind: str, h: float) -> Tuple[List[Polygon], float]:
    """
    Return the raw polygons of one random world of ``kind`` and its robot radius.

    :param seed: seed of the world
    :param kind: one of :data:`KINDS` (a world also gets a few convex obstacles besides)
    :param h: the chaser step (gaps and doors are 1 to 3 steps wide)
    """
    rng = np.random.default_rng(seed)

    def centre(spread: float = ARENA * 0.6) -> Tuple[float, float]:
        return (float(rng.uniform(-spread, spread)), float(rng.uniform(-spread, spread)))

    polys: List[Polygon] = []
    n = int(rng.integers(1, 5))
    if kind == 'convex':
        polys += [_convex(rng, centre(), rng.uniform(0.5, 2.5)) for _ in range(n + 2)]
    elif kind == 'star':
        polys += [_star(rng, centre(), rng.uniform(1.0, 3.0)) for _ in range(n)]
    elif kind == 'overlapping':
        c = centre(4.0)
        polys += [_convex(rng, (c[0] + rng.uniform(-1.5, 1.5), c[1] + rng.uniform(-1.5, 1.5)),
                          rng.uniform(0.8, 2.0)) for _ in range(n + 3)]
    elif kind == 'walls':
        polys += [_wall(rng, centre(), rng.uniform(1.5, 3.0)) for _ in range(n + 1)]
    elif kind == 'u_c':
        polys += [_u_c(rng, centre(6.0), rng.uniform(1.0, 2.5)) for _ in range(n)]
    elif kind == 'gaps':
        for _ in range(n):
            polys += _gap_pair(rng, centre(6.0), h)
    elif kind == 'enclosure':
        polys += _enclosure(rng, centre(3.0), h)
    else:
        raise ValueError(f'unknown world kind {kind!r}')
    polys += [_convex(rng, centre(), rng.uniform(0.3, 1.0)) for _ in range(int(rng.integers(3)))]
    polys = [q for p in polys for q in getattr(p, 'geoms', [p])
             if isinstance(q, Polygon) and q.is_valid and q.area > 1e-6]
    radius = 0.0 if rng.random() < 0.35 else float(rng.uniform(0.0, 0.3))
    return polys, radius


# --- the oracle ---------------------------------------------------------------------------------

class FreeRegions:
    """
    Free space computed exactly and independently of World's predicates.

    A box larger than the arena minus the union of the (inflated) obstacles, split into its
    connected parts; parts that touch (a pinch) are one, as the boundary is free.
    """

    def __init__(self, obstacles: Sequence[Polygon], pad: float = 3 * ARENA,
                 frame: Optional[Polygon] = None) -> None:
        """
        Compute the regions.

        :param obstacles: the (inflated) obstacles
        :param pad: half-side of the box about the origin
        :param frame: the box to use instead (worlds far from the origin)
        """
        frame = frame if frame is not None else box(-pad, -pad, pad, pad)
        free = frame.difference(unary_union(list(obstacles))) if obstacles else frame
        self.parts = [p for p in getattr(free, 'geoms', [free]) if p.area > 0.0]
        label = list(range(len(self.parts)))
        for i in range(len(self.parts)):
            for j in range(i):
                if self.parts[i].intersects(self.parts[j]):
                    old, new = label[i], label[j]
                    label = [new if v == old else v for v in label]
        self.label = label
        self._tree = shapely.STRtree(self.parts)

    def of(self, p: Sequence[float]) -> Optional[int]:
        """Return the free region of ``p`` (within PART_TOL); None when none or ambiguous."""
        pt = ShPoint(p)
        near = {self.label[int(i)] for i in self._tree.query(pt, predicate='dwithin',
                                                             distance=PART_TOL)}
        return near.pop() if len(near) == 1 else None
