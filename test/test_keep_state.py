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
A new World that leaves the committed path valid keeps the method's state.

docs/design.md section 27.3.

With a laser scanner the World changes on most scans, by cells newly seen (and, with range
noise, by cells marked and cleared on an obstacle's face). ``Pursuer.set_world`` keeps
Shortest Leap's pendulum lock while the locked obstacle has a successor whose boundary the
chaser is on (within a step), and Iterative Recovery's committed detour when the new World
holds every old obstacle and the detour is still free in it; otherwise the method starts
afresh as before.
"""

from chase_planner.core.pursuit import PlannerConfig, Pursuer
from chase_planner.core.world import World
from shapely.geometry import box

WALL = box(-3.0, 1.0, 3.0, 1.5)
FAR = box(10.0, 10.0, 11.0, 11.0)
TARGET = (0.1, 3.0)


def test_successor_is_the_obstacle_covering_most_of_the_old_one():
    old = World([WALL, FAR])
    new = World([FAR, box(-3.0, 1.05, 3.0, 1.5), box(20, 20, 21, 21)])
    assert new.successor(old, 0) == 1 and new.successor(old, 1) == 0
    assert World([box(-3.0, 1.0, -1.0, 1.5)]).successor(old, 0) is None     # a third of it
    assert World([FAR]).successor(old, 0) is None


def test_holding_maps_each_old_obstacle_to_the_one_that_holds_it():
    old = World([WALL, FAR], robot_radius=0.2)
    assert old.holding(old) == [0, 1]
    grown = World([FAR, box(-3.0, 1.0, 3.5, 1.5), box(20, 20, 21, 21)], robot_radius=0.2)
    held = grown.holding(old)
    assert held is not None and len(held) == 2
    assert grown.obstacles[held[0]].contains(old.obstacles[0].buffer(-1e-6))
    assert grown.obstacles[held[1]].contains(old.obstacles[1].buffer(-1e-6))
    merged = World([box(-3.0, 1.0, 11.0, 11.0)], robot_radius=0.2)     # both in one
    assert merged.holding(old) == [0, 0]
    assert World([WALL], robot_radius=0.2).holding(old) is None          # one removed
    assert World([box(-3.0, 1.0, 2.9, 1.5), FAR], robot_radius=0.2).holding(old) is None
    assert World([], robot_radius=0.2).holding(old) is None
    assert old.holding(World([], robot_radius=0.2)) == []


def _locked():
    """Return a Shortest Leap pursuer locked under the wall, and its last move along x."""
    cfg = PlannerConfig(method='shortest_leap', chaser_step=0.2, capture_radius=0.1)
    p = Pursuer(World([WALL]), cfg, (0.0, 0.5))
    for _ in range(30):
        x = p.position[0]
        r = p.tick(TARGET)
        if r.pendulum_locked:
            return p, r.position[0] - x
    raise AssertionError('no pendulum lock under the wall')


def test_shortest_leap_keeps_its_lock_when_the_world_only_grew():
    p, dx = _locked()
    lock = p.avoider._lock
    before = p.avoider
    # a new World that only adds an obstacle (first in its order): the lock stays, its obstacle
    # index translated, and the chaser walks on the same way (afresh, it would swing back)
    p.set_world(World([FAR, WALL]))
    assert p.avoider is before and p.kept_worlds == 1
    assert p.avoider._lock == (1, lock[1])
    for _ in range(3):
        x = p.position[0]
        r = p.tick(TARGET)
        assert r.pendulum_locked and (r.position[0] - x) * dx > 0
    # a World that lost the wall starts afresh
    p.set_world(World([FAR]))
    assert p.avoider is not before and not p.avoider.locked and p.kept_worlds == 1


def test_shortest_leap_keeps_its_lock_through_noise_on_the_face_and_not_further():
    p, dx = _locked()
    # a noisy cell more on the wall's face (the World did not only grow: a corner cell went):
    # the wall's successor covers it, the chaser is on its boundary, the lock stays
    noisy = box(-3.0, 1.0, 3.0, 1.5).difference(box(2.9, 1.4, 3.0, 1.5)).union(
        box(1.5, 0.95, 1.6, 1.0))
    p.set_world(World([noisy]))
    assert p.kept_worlds == 1 and p.avoider.locked
    x = p.position[0]
    assert (p.tick(TARGET).position[0] - x) * dx > 0
    # the face moved more than a step h away from the chaser: afresh
    p.set_world(World([box(-3.0, 1.22, 3.0, 3.0)]))
    assert p.kept_worlds == 1 and not p.avoider.locked
    # a World in which no obstacle covers half of the locked one: afresh
    q, _ = _locked()
    q.set_world(World([box(-3.0, 1.0, -1.0, 1.5)]))
    assert q.kept_worlds == 0 and not q.avoider.locked


def _detour():
    cfg = PlannerConfig(method='iterative_recovery', chaser_step=0.2, capture_radius=0.1)
    p = Pursuer(World([WALL]), cfg, (0.0, 0.5))
    for _ in range(30):
        p.tick(TARGET)
        if p.avoider.detour:
            return p
    raise AssertionError('no detour round the wall')


def test_iterative_recovery_keeps_its_detour_while_it_is_free():
    p = _detour()
    detour = p.avoider.detour
    p.set_world(World([WALL, FAR]))           # a far obstacle seen: the detour goes on
    assert p.kept_worlds == 1 and p.avoider.detour == detour
    r = p.tick(TARGET)
    assert r.path[-1] == detour[-1]           # still heading for the same vertex
    # an obstacle across the rest of the detour: afresh
    end = p.avoider.detour[-1]
    block = box(end[0] - 0.3, end[1] - 0.3, end[0] + 0.3, end[1] + 0.3)
    p.set_world(World([WALL, FAR, block]))
    assert p.kept_worlds == 1 and p.avoider.detour == ()


def test_iterative_recovery_starts_afresh_when_an_obstacle_shrank():
    p = _detour()
    p.set_world(World([box(-3.0, 1.0, 2.0, 1.5)]))
    assert p.kept_worlds == 0 and p.avoider.detour == ()
