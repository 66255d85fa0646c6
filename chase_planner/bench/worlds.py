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
Every world the benchmarks generate, seeded: one module, so that one generator serves them all.

* :func:`random_scenario` / :func:`enclosed_scenario` (the method benchmark): convex or concave,
  overlapping obstacles. Obstacle centres are uniform in a square whose side grows with the
  square root of the count, so the density (and thus the kind of chase) stays the same from 10
  to 1,000 obstacles. Polygons overlap freely; the World unions them, which is how rings and
  pockets arise.
* :func:`random_scenario` with kind ``star`` and :func:`maze_scenario` (the exact pursuit
  benchmark): star-shaped obstacles, and a perfect maze of walled rooms.
* :func:`generated_world` (the core benchmark): rotated boxes at a constant density, 100 to
  100,000 of them.
* :func:`grid_map` (the node benchmark): a GeoJSON map of unit squares on a grid.
"""

from dataclasses import dataclass
import json
import logging
import math
from pathlib import Path
from typing import List, Optional, Tuple

from chase_planner.core.geometry import dist, Point
from chase_planner.core.world import World
import numpy as np
from shapely.affinity import rotate, translate
from shapely.geometry import box, Polygon

__all__ = ['RandomScenario', 'SPACING', 'enclosed_scenario', 'generated_world', 'grid_map',
           'maze_scenario', 'random_scenario']

_LOG = logging.getLogger(__name__)

#: metres of square side per square root of the obstacle count
SPACING = 6.0


@dataclass(frozen=True)
class RandomScenario:
    """One generated chase: obstacles, start of chaser and target, the target's bounds."""

    polygons: Tuple[Polygon, ...]
    chaser: Point
    target: Point
    bounds: Tuple[float, float, float, float]


def _convex(rng: np.random.Generator) -> Polygon:
    n = int(rng.integers(3, 9))
    r = rng.uniform(0.5, 2.5)
    ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    pts = [(r * math.cos(a), r * math.sin(a)) for a in ang]
    p = Polygon(pts).convex_hull
    if not isinstance(p, Polygon) or p.area < 0.05:
        p = Polygon([(-r, -r), (r, -r), (r, r), (-r, r)])
    return p


def _concave(rng: np.random.Generator) -> Polygon:
    w, h = rng.uniform(1.0, 5.0), rng.uniform(1.0, 5.0)
    kind = int(rng.integers(0, 3))
    if kind == 0:  # L
        p = Polygon([(0, 0), (w, 0), (w, h / 3), (w / 3, h / 3), (w / 3, h), (0, h)])
    elif kind == 1:  # U
        p = Polygon([(0, 0), (w, 0), (w, h), (2 * w / 3, h), (2 * w / 3, h / 4),
                     (w / 3, h / 4), (w / 3, h), (0, h)])
    else:  # star
        n = int(rng.integers(5, 10))
        radii = rng.uniform(0.4, 2.5, n)
        p = Polygon([(radii[k] * math.cos(2 * math.pi * k / n),
                      radii[k] * math.sin(2 * math.pi * k / n)) for k in range(n)])
    return translate(p, -p.centroid.x, -p.centroid.y)


def _star(rng: np.random.Generator) -> Polygon:
    """Return a star: 5 to 9 spikes, so half of its corners are reflex."""
    n = int(rng.integers(5, 10))
    outer = rng.uniform(1.0, 2.5, n)
    inner = rng.uniform(0.3, 0.8, n)
    pts = []
    for k in range(n):
        a = 2 * math.pi * k / n
        pts.append((outer[k] * math.cos(a), outer[k] * math.sin(a)))
        a += math.pi / n
        pts.append((inner[k] * math.cos(a), inner[k] * math.sin(a)))
    return Polygon(pts)


#: the polygon makers of :func:`random_scenario`, by kind (the index seeds the generator)
_MAKERS = {'convex': (0, _convex), 'concave': (1, _concave), 'star': (3, _star)}


def random_scenario(count: int, kind: str, seed: int,
                    chase_range: Tuple[float, float] = (8.0, 20.0),
                    max_tries: int = 200) -> RandomScenario:
    """
    Return a seeded random world of ``count`` obstacles and a reachable chase in it.

    :param count: number of polygons before the union.
    :param kind: ``convex``, ``concave`` or ``star`` (star-shaped polygons).
    :param seed: seed of the numpy Generator (equal seeds, equal scenarios).
    :param chase_range: straight-line distance between the chaser's and target's starts.
    """
    if kind not in _MAKERS:
        raise ValueError(f'kind must be convex, concave or star, got {kind!r}')
    key, make = _MAKERS[kind]
    rng = np.random.default_rng([count, key, seed])
    side = SPACING * math.sqrt(count)
    polys: List[Polygon] = []
    for _ in range(count):
        p = rotate(make(rng), float(rng.uniform(0.0, 180.0)), origin=(0, 0))
        polys.append(translate(p, float(rng.uniform(0, side)), float(rng.uniform(0, side))))
    world = World(polys)
    bounds = (-2.0, -2.0, side + 2.0, side + 2.0)
    lo, hi = chase_range
    hi = min(hi, side)
    lo = min(lo, 0.5 * hi)
    chaser: Optional[Point] = None
    for _ in range(max_tries):
        c = (float(rng.uniform(0, side)), float(rng.uniform(0, side)))
        if not world.is_free(c):
            continue
        for _ in range(20):
            a = rng.uniform(0.0, 2.0 * math.pi)
            d = rng.uniform(lo, hi)
            t = (c[0] + d * math.cos(a), c[1] + d * math.sin(a))
            inside = bounds[0] <= t[0] <= bounds[2] and bounds[1] <= t[1] <= bounds[3]
            if inside and world.is_free(t) and world.same_region(c, t) and dist(c, t) > 0:
                return RandomScenario(tuple(polys), c, t, bounds)
        chaser = c
    raise RuntimeError(f'no reachable chase found in {count} {kind} obstacles (seed {seed}, '
                       f'last chaser {chaser})')


def enclosed_scenario(count: int, seed: int, inner: float = 3.0,
                      wall: float = 1.0) -> RandomScenario:
    """
    Return a random convex world whose target sits in a walled square: unreachable.

    The wall (a square ring of half-width ``inner`` + ``wall``) is one more polygon; the other
    obstacles may overlap it. The chaser starts outside, 8 to 20 m from the target.

    :param count: number of random convex polygons besides the wall.
    :param seed: seed of the numpy Generator.
    """
    base = random_scenario(count, 'convex', seed)
    rng = np.random.default_rng([count, 2, seed])
    side = SPACING * math.sqrt(count)
    for _ in range(200):
        t = (float(rng.uniform(0, side)), float(rng.uniform(0, side)))
        r = inner + wall
        ring = Polygon([(t[0] - r, t[1] - r), (t[0] + r, t[1] - r), (t[0] + r, t[1] + r),
                        (t[0] - r, t[1] + r)],
                       [[(t[0] - inner, t[1] - inner), (t[0] + inner, t[1] - inner),
                         (t[0] + inner, t[1] + inner), (t[0] - inner, t[1] + inner)]])
        polys = base.polygons + (ring,)
        world = World(polys)
        if not world.is_free(t):
            continue
        for _ in range(50):
            a = rng.uniform(0.0, 2.0 * math.pi)
            d = rng.uniform(8.0, 20.0)
            c = (t[0] + d * math.cos(a), t[1] + d * math.sin(a))
            if world.is_free(c) and not world.same_region(c, t):
                bounds = (t[0] - inner, t[1] - inner, t[0] + inner, t[1] + inner)
                return RandomScenario(polys, c, t, bounds)
    raise RuntimeError(f'no enclosed chase found (count {count}, seed {seed})')


def maze_scenario(cells: int, seed: int, size: float = 3.0,
                  wall: float = 0.3) -> RandomScenario:
    """
    Return a seeded perfect maze of ``cells`` x ``cells`` rooms; chase from corner to corner.

    The maze is carved by a depth-first walk (one path between any two rooms); each remaining
    wall is a ``wall``-thick rectangle and the World unions them into one obstacle with holes.
    The chaser starts in the room at the origin, the target in the opposite one, and the
    target's bounds are the inside of the maze.

    :param cells: rooms per side.
    :param seed: seed of the numpy Generator.
    :param size: side of a room, metres.
    :param wall: wall thickness, metres.
    """
    rng = np.random.default_rng([cells, 4, seed])
    seen = np.zeros((cells, cells), dtype=bool)
    open_walls = set()
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= i + di < cells and 0 <= j + dj < cells and not seen[i + di, j + dj]]
        if not nbrs:
            stack.pop()
            continue
        n = nbrs[int(rng.integers(0, len(nbrs)))]
        open_walls.add(frozenset(((i, j), n)))
        seen[n] = True
        stack.append(n)
    w = 0.5 * wall
    polys = []
    for i in range(cells + 1):          # vertical walls at x = i * size, room (i - 1, j) | (i, j)
        for j in range(cells):
            if 0 < i < cells and frozenset(((i - 1, j), (i, j))) in open_walls:
                continue
            x = i * size
            polys.append(box(x - w, j * size - w, x + w, (j + 1) * size + w))
    for j in range(cells + 1):          # horizontal walls at y = j * size
        for i in range(cells):
            if 0 < j < cells and frozenset(((i, j - 1), (i, j))) in open_walls:
                continue
            y = j * size
            polys.append(box(i * size - w, y - w, (i + 1) * size + w, y + w))
    c = (0.5 * size, 0.5 * size)
    t = ((cells - 0.5) * size, (cells - 0.5) * size)
    bounds = (w, w, cells * size - w, cells * size - w)
    return RandomScenario(tuple(polys), c, t, bounds)


def generated_world(n: int, seed: int = 0) -> World:
    """
    Return ``n`` random rotated boxes at about one obstacle per 9 square metres.

    :param n: number of boxes; the square they lie in has a side of ``3 * sqrt(n)`` metres.
    :param seed: seed of the numpy Generator.
    """
    rng = np.random.default_rng(seed)
    side = 3.0 * np.sqrt(n)
    polys = []
    for _ in range(n):
        x, y = rng.uniform(0, side, 2)
        w, h = rng.uniform(0.3, 1.5, 2)
        polys.append(rotate(box(x, y, x + w, y + h), float(rng.uniform(0, 180))))
    return World(polys)


def grid_map(path: Path, n: int = 100) -> str:
    """
    Write a map of ``n`` unit squares on a 3 m grid; return its path.

    The chaser starts at (-2, 0.5) and the target at (3 * sqrt(n) + 2, 0.5): the straight line
    between them runs through the first row of squares, so the planner keeps avoiding.
    """
    side = max(1, int(round(n ** 0.5)))
    feats = []
    for k in range(n):
        x, y = 3.0 * (k % side), 3.0 * (k // side)
        ring = [[x, y], [x + 1, y], [x + 1, y + 1], [x, y + 1], [x, y]]
        feats.append({'type': 'Feature', 'properties': {'id': f'sq{k}'},
                      'geometry': {'type': 'Polygon', 'coordinates': [ring]}})
    path.write_text(json.dumps({'type': 'FeatureCollection', 'features': feats}))
    return str(path)
