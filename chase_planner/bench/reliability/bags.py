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


"""The damaged bags: the committed sample bags damaged, every entry point run on each."""

from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

__all__ = ['fuzz_bag_files']


def _sample_bags() -> List[str]:
    root = Path(__file__).resolve().parents[3] / 'bags'
    return sorted(str(p) for p in root.glob('*-*') if p.is_dir())


def fuzz_bag_files(count: int, seed: int = 0, sources: Optional[Sequence[str]] = None,
                   main: Any = None) -> Dict[str, Any]:
    """
    Damage ``count`` copies of the committed sample bags; run every entry point on each.

    Uses :func:`chase_planner.bench.badbags.fuzz_bags` (each variant through ``chase replay``,
    ``chase plot``, ``chase bag-repair`` and the library readers, in this process).

    :param count: variants in all (spread over the sample bags, damaged as they are and as a
        copy with CRCs)
    :param main: ``chase``'s main function to run the commands in this process (None: in
        subprocesses, much slower)
    """
    import shutil
    import tempfile
    try:
        from chase_planner.bench.badbags import fuzz_bags
    except ImportError:
        return {'available': False}
    sources = list(sources) if sources is not None else _sample_bags()
    per = max(1, count // (2 * len(sources)))
    work = tempfile.mkdtemp(prefix='chase-reliability-bags-')
    try:
        r = fuzz_bags(sources, work, per, seed=seed, main=main)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {'available': True, 'variants': r.variants, 'runs': r.runs,
            'tracebacks': r.tracebacks, 'violations': len(r.violations),
            'examples': [' / '.join(v)[:300] for v in r.violations[:5]], 'codes': r.codes}
