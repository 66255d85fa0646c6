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
The obstacle avoidance methods: ``METHODS`` maps each :class:`Method` to its Avoider class.

The table is written out here (no registration by import side effect); adding a method is a
:class:`~chase_planner.core.params.Method` member, an Avoider subclass with that ``name`` and
its entry below.
"""

from typing import Dict, Type

from chase_planner.core.avoidance.base import Avoider, Step
from chase_planner.core.avoidance.bug import Bug0, Bug1, Bug2
from chase_planner.core.avoidance.dstar_lite import DStarLite
from chase_planner.core.avoidance.iterative_recovery import IterativeRecovery
from chase_planner.core.avoidance.shortest_leap import ShortestLeap
from chase_planner.core.avoidance.visibility import Visibility
from chase_planner.core.params import Method

__all__ = ['Avoider', 'METHODS', 'Step']

#: method name -> Avoider class; keys are :class:`Method` members (plain strings look them up)
METHODS: Dict[Method, Type[Avoider]] = {cls.name: cls for cls in (
    ShortestLeap, IterativeRecovery, Bug0, Bug1, Bug2, Visibility, DStarLite)}

if set(METHODS) != set(Method):  # pragma: no cover  (a method without a class, or the reverse)
    raise ImportError(f'METHODS and Method disagree: {sorted(set(Method) ^ set(METHODS))}')
