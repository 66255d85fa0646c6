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

"""Trace files of ``chase sim`` (fixed keys, docs/design.md section 5.6)."""

import json
import math
from pathlib import Path
from typing import Any, Union

from chase_planner.core.trace import TICK_KEYS, Trace, TRACE_KEYS
from chase_planner.errors import UsageError

__all__ = ['read_trace', 'TICK_KEYS', 'TRACE_KEYS', 'write_trace']


def write_trace(trace: Trace, path: Union[str, Path]) -> None:
    """Write a trace as JSON (atomically: a partial file never replaces a good one)."""
    p = Path(path)
    tmp = p.with_name(p.name + '.part')
    tmp.write_text(json.dumps(trace, allow_nan=False, separators=(',', ':')) + '\n',
                   encoding='utf-8')
    tmp.replace(p)


def _finite_pair(v: Any) -> bool:
    return (isinstance(v, list) and len(v) == 2
            and all(isinstance(c, (int, float)) and math.isfinite(c) for c in v))


def read_trace(path: Union[str, Path]) -> Trace:
    """
    Read and check a trace file.

    :raises UsageError: when the file is missing, not JSON or lacks the fixed keys.
    """
    p = Path(path)
    try:
        trace = json.loads(p.read_text(encoding='utf-8'))
    except OSError as exc:
        raise UsageError(f'cannot read trace {str(p)!r}: {exc.strerror or exc}') from None
    except ValueError as exc:
        raise UsageError(f'{p}: not valid JSON: {exc}') from None
    if not isinstance(trace, dict):
        raise UsageError(f'{p}: a trace must be a JSON object')
    missing = [k for k in TRACE_KEYS if k not in trace]
    if missing:
        raise UsageError(f'{p}: not a chase trace (missing {", ".join(missing)})')
    for i, t in enumerate(trace['ticks']):
        if not isinstance(t, dict) or any(k not in t for k in TICK_KEYS):
            raise UsageError(f'{p}: tick {i} lacks one of {", ".join(TICK_KEYS)}')
        if not (_finite_pair(t['target']) and _finite_pair(t['chaser'])
                and all(_finite_pair(q) for q in t['moved'])):
            raise UsageError(f'{p}: tick {i} has a bad position')
    return trace
