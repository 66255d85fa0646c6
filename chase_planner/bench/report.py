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


"""What the benchmark parts share when they write their report sections."""

import math
from typing import Any

__all__ = ['cell']


def cell(v: Any, fmt: str = '.2f') -> str:
    """
    Return ``v`` formatted for a report table: ``-`` for a figure not measured (None or NaN).

    :param v: the figure
    :param fmt: its format spec
    """
    return '-' if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)
