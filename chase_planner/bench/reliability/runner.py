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
The runner of the reliability suite: the parts at full or quick size, and the report.

:func:`run_reliability` runs the chosen parts (:data:`PARTS`), :func:`to_markdown` renders the
report ``chase reliability`` writes (docs/reliability.md with ``--update-docs``): the goals of
every part in one table, then each part's section in the order of :data:`PARTS`.
"""

import logging
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import chase_planner.bench.reliability.fuzzers as fuzzers
import chase_planner.bench.reliability.node_checks as node_checks
from chase_planner.bench.reliability.report import ALL_METHODS
import chase_planner.bench.reliability.signals as signals
import chase_planner.bench.reliability.soak as soak
import chase_planner.bench.reliability.sweeps as sweeps

__all__ = ['DEFAULT_PARTS', 'PARTS', 'SIZES', 'run_reliability', 'to_markdown']

_LOG = logging.getLogger(__name__)

#: sizes of each part: full (``make reliability``) and quick (``--quick``); the test suite
#: passes its own smaller ones
SIZES = {
    'full': {'worlds': 500, 'ticks': 200, 'targets': 10000, 'polygons': 5000, 'maps': 10000,
             'params': 2000, 'node_params': 12, 'bags': 216, 'kills': 20,
             'map_polygons': 140000, 'flood_points': 100000, 'signal_cycles': 100},
    'quick': {'worlds': 14, 'ticks': 60, 'targets': 1000, 'polygons': 500, 'maps': 500,
              'params': 300, 'node_params': 6, 'bags': 24, 'kills': 2, 'map_polygons': 5000,
              'flood_points': 20000, 'signal_cycles': 2},
}

#: every part, in the order of the report
PARTS = ('sweep', 'fuzz', 'nodes', 'signals', 'soak')
#: the parts run when none is chosen (the signal loop and the soak run only when asked: at full
#: size the loop is 2,000 start/signal cycles, about two hours; the soak runs for its minutes)
DEFAULT_PARTS = ('sweep', 'fuzz', 'nodes')

#: part -> (its rows of the goals table, its section), in the order of :data:`PARTS`
_REPORT: Tuple[Tuple[str, Callable[[Dict[str, Any]], List[Tuple[str, str]]],
                     Callable[[Dict[str, Any]], List[str]]], ...] = (
    ('sweep', sweeps.goals, sweeps.section),
    ('fuzz', fuzzers.goals, fuzzers.section),
    ('nodes', node_checks.goals, node_checks.section),
    ('signals', signals.goals, signals.section),
    ('soak', soak.goals, soak.section),
)


def run_reliability(quick: bool = False, parts: Sequence[str] = DEFAULT_PARTS,
                    seed: int = 0, workers: Optional[int] = None, main: Any = None,
                    soak_minutes: float = 30.0, plot: Optional[str] = None,
                    soak_logs: Optional[str] = None) -> Dict[str, Any]:
    """
    Run the chosen parts at full or quick size (:data:`SIZES`); return their counts.

    :param quick: the quick sizes
    :param parts: any of :data:`PARTS`
    :param seed: the seed of every part
    :param workers: sweep processes (default: the CPUs this process may use)
    :param main: ``chase``'s main function for the bag fuzzer (see
        :func:`~chase_planner.bench.reliability.bags.fuzz_bag_files`)
    :param soak_minutes: how long the soak runs (``--soak MINUTES``)
    :param plot: the PNG the soak plots RSS and tick period in (None: no plot)
    :param soak_logs: a directory for the output of the soak's processes (None: not kept)
    """
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        raise ValueError(f'unknown reliability part(s) {", ".join(unknown)}; choose from '
                         f'{", ".join(PARTS)}')
    sizes = SIZES['quick' if quick else 'full']
    out: Dict[str, Any] = {'quick': quick, 'seed': seed, 'sizes': dict(sizes)}
    if 'sweep' in parts:
        _LOG.info('sweep: %d worlds x %d methods x %d ticks', sizes['worlds'],
                  len(ALL_METHODS), sizes['ticks'])
        out['sweep'] = sweeps.sweep(sizes['worlds'], sizes['ticks'], seed,
                                    workers if workers is not None else sweeps.usable_cpus())
    if 'fuzz' in parts:
        out['fuzz'] = fuzzers.fuzz(sizes, seed, main)
    if 'nodes' in parts:
        out['nodes'] = node_checks.nodes(sizes, seed)
    if 'signals' in parts:
        n = sizes['signal_cycles']
        _LOG.info('signals: %d cycle(s) x %d executables x 2 signals x 2 SIGINT modes', n,
                  len(signals.ALL))
        out['signals'] = signals.run_signal_cycles(n, seed=seed)
    if 'soak' in parts:
        out['soak'] = soak.run_soak(soak_minutes * 60.0, plot=plot, seed=seed,
                                    logs=soak_logs)
    return out


def to_markdown(r: Dict[str, Any]) -> str:
    """Return the report of a :func:`run_reliability` result (docs/reliability.md)."""
    lines = ['## Goals', '', '| goal | result |', '|---|---|']
    done = [(goals, section, r[name]) for name, goals, section in _REPORT if r.get(name)]
    lines += [f'| {g} | {res} |' for goals, _, part in done for g, res in goals(part)]
    for _, section, part in done:
        lines += section(part)
    lines += ['', '## Item 8 (a flaky test under load)', '',
              'Not measured by this command: the suite has no timed asserts, replay reproduces '
              'bags recorded under load (test/test_replay_recorded.py), and the test-size suite '
              '(test/test_reliability_suite.py) is run five times in a row under two busy loops '
              'when this report is renewed.']
    return '\n'.join(lines) + '\n'
