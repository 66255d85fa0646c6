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
A lost member, a lost assigner: the time-out logic of the core, time passed in.

docs/design.md section 14.8: a chaser of another process last heard at t is lost once the
assigner's time passes t + heartbeat_timeout (not at it), reported once, and its target goes to
the survivors at that update; heard again, it gets a target from the next solution; a new
assigner makes no solution during its wait; a member's lease on the assigner is the same logic.
"""

import math

from chase_planner.core.fleet import FleetAssigner, Heartbeats
from chase_planner.core.params import FleetParams, ParamError, Spare
from chase_planner.core.world import World
import pytest

T = 1.0
H = 0.5
EMPTY = World([])


def _one_to_one(a):
    own = [j for j in a.owners if j is not None]
    assert len(own) == len(set(own)), a.owners


def test_a_key_heard_at_t_is_alive_up_to_t_plus_timeout_and_lost_after_it_once():
    beats = Heartbeats(T)
    assert not beats.alive(3, 0.0) and beats.expire(100.0) == ()    # never heard: not lost
    assert beats.heard(3, 10.0) is False
    assert beats.alive(3, 10.0 + T) and beats.expire(10.0 + T) == ()
    assert beats.silence(3, 10.25) == pytest.approx(0.25)
    assert not beats.alive(3, 10.0 + T + 1e-6)
    assert beats.expire(10.0 + T + 1e-6) == (3,)
    assert beats.expire(12.0) == () and beats.lost == (3,)           # reported once
    assert beats.heard(3, 13.0) is True and beats.lost == ()         # a rejoin
    assert beats.heard(3, 13.5) is False
    assert beats.expire(13.5 + T) == () and beats.expire(13.5 + 2 * T) == (3,)


def test_a_late_message_does_not_move_the_last_heard_time_back():
    beats = Heartbeats(T)
    beats.heard(1, 5.0)
    beats.heard(1, 4.0)
    assert beats.alive(1, 5.0 + T) and beats.expire(5.0 + T) == ()


def test_no_timeout_means_never_lost_and_a_bad_timeout_is_refused():
    beats = Heartbeats(math.inf)
    beats.heard(0, 0.0)
    assert beats.expire(1e12) == () and beats.alive(0, 1e12)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match='timeout'):
            Heartbeats(bad)


def _assigner(**kw):
    return FleetAssigner(0.1, Spare.HOLD, 1000, lost_after=T, **kw)


def test_a_silent_chaser_is_lost_after_the_timeout_and_its_target_goes_to_a_survivor():
    # chaser 0 is the assigner's own (never heard, never lost); chaser 1 another process's
    fa = _assigner()
    pos = [(0.0, 0.0), (10.0, 0.0)]
    targets = [(1.0, 0.0), (11.0, 0.0)]
    fa.heard(1, 0.0)
    a = fa.update(EMPTY, pos, H, targets, now=0.0)
    assert a.owners == (0, 1)
    fa.captured(0)
    a = fa.update(EMPTY, pos, H, [None, targets[1]], now=0.5)
    assert a.owners == (None, 1)                   # chaser 0 is spare and holds
    # heard last at 0.0: still alive at exactly 0.0 + T, nothing changes
    assert fa.update(EMPTY, pos, H, [None, targets[1]], now=T) is None
    assert fa.newly_lost == () and fa.lost == ()
    a = fa.update(EMPTY, pos, H, [None, targets[1]], now=T + 0.05)
    assert fa.newly_lost == (1,) and fa.lost == (1,)
    assert a is not None and a.owners == (1, None) and a.targets == (1, None)
    assert fa.update(EMPTY, pos, H, [None, targets[1]], now=T + 0.1) is None
    assert fa.newly_lost == ()                      # the loss is reported once
    # heard again: the next update decides, and the rejoined chaser (nearer) takes its target
    assert fa.heard(1, 2.0) is True
    assert fa.current.owners == (1, None)          # nothing given before that decision
    a = fa.update(EMPTY, pos, H, [None, targets[1]], now=2.0)
    assert a is not None and a.owners == (None, 1)
    _one_to_one(a)


def test_lost_chasers_own_nothing_and_no_target_gets_two_owners():
    fa = _assigner()
    pos = [(0.0, 0.0), (0.0, 2.0), (5.0, 0.0), (5.0, 2.0)]
    targets = [(6.0, 0.0), (6.0, 2.0), (1.0, 0.0), (1.0, 2.0)]
    for k in (2, 3):
        fa.heard(k, 0.0)
    seen = [fa.update(EMPTY, pos, H, targets, now=0.0)]
    assert seen[0].owners == (2, 3, 0, 1)
    fa.heard(2, 0.9)
    seen.append(fa.update(EMPTY, pos, H, targets, now=T + 0.01))     # 3 is lost, 2 is not
    assert fa.newly_lost == (3,)
    assert seen[-1].owners == (2, 3, 0, None)       # 3's target waits: three chasers left
    seen.append(fa.update(EMPTY, pos, H, targets, now=2.0))          # now 2 is lost as well
    assert fa.newly_lost == (2,) and fa.lost == (2, 3)
    assert seen[-1].owners == (2, 3, None, None)
    for k in (2, 3):
        assert fa.heard(k, 3.0)
    seen.append(fa.update(EMPTY, pos, H, targets, now=3.0))
    assert seen[-1].owners == (2, 3, 0, 1)                            # all four again
    for a in seen:
        _one_to_one(a)


def test_a_new_assigner_decides_first_after_its_wait():
    fa = _assigner(wait=2.0)
    pos = [(0.0, 0.0), (5.0, 0.0)]
    targets = [(1.0, 0.0)]
    assert fa.update(EMPTY, pos, H, targets, now=100.0) is None
    assert fa.update(EMPTY, pos, H, targets, now=101.99) is None and fa.current is None
    assert fa.update(EMPTY, pos, H, targets, now=102.0).owners == (0, None)


def test_without_time_nothing_is_ever_lost():
    fa = _assigner()
    fa.heard(1, 0.0)
    a = fa.update(EMPTY, [(0.0, 0.0), (3.0, 0.0)], H, [(-1.0, 0.0), (4.0, 0.0)])
    assert a.owners == (0, 1) and fa.newly_lost == ()


def test_heartbeat_timeout_must_span_ten_ticks():
    FleetParams(heartbeat_timeout=1.0, tick_rate=10.0)
    with pytest.raises(ParamError, match="'heartbeat_timeout' = 0.5: must be at least 10 tick"):
        FleetParams(heartbeat_timeout=0.5, tick_rate=10.0)
    with pytest.raises(ParamError, match='heartbeat_timeout'):
        FleetParams(heartbeat_timeout=2.0, tick_rate=1.0)
