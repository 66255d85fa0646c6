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
The World builder prepares the visibility graph of each new World before handing it over.

The tick then finds every static edge made (docs/design.md section 20); an obstacle added on
the topic updates the last World's graph, and a failing preparation costs the graph, never the
World.
"""

import time

from chase_planner.core.avoidance.visibility import prepare, VisibilityGraph
from chase_planner.core.obstacles import ObstacleStore
from chase_planner.core.world import World
from chase_planner.ros.world_builder import WorldBuilder
import pytest
from shapely.geometry import box


def _next_update(builder, timeout=20.0):
    """Wait (bounded, on the builder's own state) for the next finished build."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        got = builder.take()
        if got:
            return got[-1]
        with builder._cv:
            builder._cv.wait(0.01)
    raise AssertionError('no World built in time')


def test_each_new_world_comes_with_its_complete_graph_made_from_the_last():
    store = ObstacleStore()
    store.set_map([box(0, 0, 2, 2), box(5, 0, 7, 2)])
    seen = []

    def hook(world, previous):
        seen.append(previous)
        prepare(world, previous)

    builder = WorldBuilder(store, 0.0, prepare=hook)
    try:
        first = World(store.polygons())
        builder.warm(first)
        builder.apply(7, [(3, 3), (4, 3), (4, 4), (3, 4)])
        update = _next_update(builder)
        assert update.world is not None
        graph = VisibilityGraph.of(update.world)
        assert graph.complete                   # made before the World was handed over
        assert seen == [None, first]            # the start World first, then from it
        fresh = VisibilityGraph(update.world)
        assert fresh.build()
        assert sorted(graph.edges[2].tolist()) == pytest.approx(sorted(fresh.edges[2].tolist()))
    finally:
        builder.close()


def test_a_failing_preparation_keeps_the_world_and_says_so():
    store = ObstacleStore()

    def hook(world, previous):
        raise RuntimeError('no graph today')

    builder = WorldBuilder(store, 0.0, prepare=hook)
    try:
        builder.apply(1, [(0, 0), (1, 0), (1, 1)])
        update = _next_update(builder)
        assert update.world is not None and len(update.world) == 1
        assert [e.kind for e in update.events] == ['world_error']
        assert 'no graph today' in update.events[0].text
    finally:
        builder.close()
