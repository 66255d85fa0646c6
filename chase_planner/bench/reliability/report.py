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


"""What the parts of the reliability suite share: the methods they run and the goal words."""

from chase_planner.core.avoidance import METHODS

__all__ = ['ALL_METHODS', 'met']


#: the methods swept, in the order of the report
ALL_METHODS = tuple(sorted(m.value for m in METHODS))


def met(ok: bool) -> str:
    """Return the word of the goals table for a goal that is (not) met."""
    return 'met' if ok else '**not met**'
