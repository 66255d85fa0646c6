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

"""The planner's status words and a chase's outcomes: one vocabulary for every part."""

import enum

__all__ = ['BEFORE_CHASE', 'Outcome', 'Status', 'VERDICTS']


class Status(str, enum.Enum):
    """
    The planner's status words (a fixed interface, docs/design.md section 4).

    An avoider's step reports CHASING, AVOIDING or UNREACHABLE; the pursuer adds the others
    (WAITING_FOR_MAP: the planner node holds before its obstacles have come, docs/design.md
    section 17).
    """

    IDLE = 'IDLE'
    CHASING = 'CHASING'
    AVOIDING = 'AVOIDING'
    CAPTURED = 'CAPTURED'
    UNREACHABLE = 'UNREACHABLE'
    TARGET_LOST = 'TARGET_LOST'
    WAITING_FOR_MAP = 'WAITING_FOR_MAP'

    def __str__(self) -> str:
        return self.value


#: the words that end a chase
VERDICTS = (Status.CAPTURED, Status.UNREACHABLE)
#: the holds before a chase begins: no target yet, or no obstacles yet
BEFORE_CHASE = (Status.IDLE, Status.WAITING_FOR_MAP)


class Outcome(str, enum.Enum):
    """How a whole chase ended: the ``outcome`` of ``chase sim`` and of a trace (fixed)."""

    CAPTURED = 'captured'
    UNREACHABLE = 'unreachable'
    TIMEOUT = 'timeout'

    def __str__(self) -> str:
        return self.value

    @classmethod
    def of(cls, status: str) -> 'Outcome':
        """Return the outcome a chase has when its last status word is ``status``."""
        return {Status.CAPTURED: cls.CAPTURED, Status.UNREACHABLE: cls.UNREACHABLE}.get(
            status, cls.TIMEOUT)
