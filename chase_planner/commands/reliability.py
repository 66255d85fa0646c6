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
``chase reliability``: the reliability suite of :mod:`chase_planner.bench.reliability`.

The report goes to ``--out FILE`` (default ``./chase-reliability.md``) or ``-`` (stdout); only
``--update-docs`` rewrites the committed docs/reliability.md. ``--sweep``, ``--fuzz`` and
``--nodes`` run one part (default all three); ``--quick`` is a short run. ``--soak MINUTES``
runs the soak (only when asked), plots it next to the report (``<report>-soak.png``) and
keeps the output of its processes there (``<report>-soak-logs/``); a
soak's figures go into docs/reliability.md by hand, so it takes no ``--update-docs``, and
``--update-docs`` keeps that file's soak section (the end of the file, from its heading). The
exit code is 0 whether or not a goal is met: the report says which are.
"""

import argparse
import json
import logging
import math
from pathlib import Path
import sys
import time

from chase_planner.commands.bench import docs_dir
from chase_planner.errors import UsageError

__all__ = ['DEFAULT_OUT', 'DOCS_REPORT', 'HELP', 'SOAK_HEADING', 'add_arguments', 'kept_soak',
           'run']

HELP = 'run the reliability suite; report to ./chase-reliability.md (--out, --update-docs)'
PARTS = ('sweep', 'fuzz', 'nodes')
#: parts run only when asked (their flag): the start/signal loop takes about two hours at full
#: size (100 cycles of each executable, signal and SIGINT mode), a minute or two with --quick
ON_REQUEST = ('signals',)
#: the longest soak, minutes (a day)
MAX_SOAK = 1440.0
DEFAULT_OUT = 'chase-reliability.md'
DOCS_REPORT = 'reliability.md'
#: the heading of the soak's section; docs/reliability.md has it last, written by hand
SOAK_HEADING = '## Soak (issue item 5)'
HEADER = ('# Reliability\n\nWritten by `{command}`{make}: seeded, so the same command gives '
          'the same counts (times and memory vary). The goals are those of the reliability '
          'issue; the test-size run is test/test_reliability_suite.py.\n\n')


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the part selectors and the output options."""
    for part in PARTS:
        p.add_argument(f'--{part}', action='store_true', help=f'run the {part} part')
    p.add_argument('--signals', action='store_true',
                   help='run the start/signal loop: every executable started and sent SIGINT '
                   'or SIGTERM at a random moment 0-3 s after start, SIGINT at its default and '
                   'inherited as ignored, under two busy loops (100 cycles of each; --quick 2); '
                   'not part of the default run')
    p.add_argument('--soak', type=float, default=None, metavar='MINUTES',
                   help='run the soak for MINUTES: the four nodes and a fleet of 50 at 50 Hz; '
                   'RSS, tick periods, counters and errors, plotted to <report>-soak.png')
    p.add_argument('--quick', action='store_true', help='small sizes (about a minute)')
    p.add_argument('--seed', type=int, default=0, help='seed of every part (default 0)')
    p.add_argument('--out', default=None, metavar='FILE',
                   help=f'report file (default ./{DEFAULT_OUT}); - for stdout')
    p.add_argument('--json', default=None, metavar='FILE', help='also write the raw counts')
    p.add_argument('--update-docs', action='store_true',
                   help=f'rewrite the committed docs/{DOCS_REPORT}')


def kept_soak(old: str) -> str:
    """
    Return the soak section of a committed report: from its heading to the end ('' if none).

    :param old: the text of docs/reliability.md as it is
    """
    at = old.find('\n' + SOAK_HEADING + '\n')
    return '' if at < 0 else old[at:]


def run(args: argparse.Namespace) -> int:
    """Run the chosen parts and write the report."""
    from chase_planner.bench.reliability import run_reliability, to_markdown
    if args.update_docs and args.out is not None:
        raise UsageError('--update-docs writes docs/; it takes no --out')
    soak = getattr(args, 'soak', None)
    if soak is not None and not (math.isfinite(soak) and 0.0 < soak <= MAX_SOAK):
        raise UsageError(f'--soak: {soak:g} minutes is not in (0, {MAX_SOAK:g}]')
    if soak is not None and args.update_docs:
        raise UsageError('--soak takes no --update-docs: a soak goes into docs/reliability.md '
                         'by hand (section Soak); write it with --out')
    if args.update_docs:
        out = docs_dir() / DOCS_REPORT
        if not docs_dir().is_dir():
            raise UsageError(f'--update-docs: no {docs_dir()} (run it in a source checkout)')
    else:
        name = args.out if args.out is not None else DEFAULT_OUT
        out = None if name == '-' else Path(name)
    asked = [p for p in PARTS + ON_REQUEST if getattr(args, p, False)]
    parts = asked or ([] if soak is not None else list(PARTS))
    words = ['chase reliability'] + (['--update-docs'] if args.update_docs else []) + [
        f'--{p}' for p in parts if asked] + (
        [f'--soak {soak:g}'] if soak is not None else []) + (
        ['--quick'] if args.quick else []) + ([f'--seed {args.seed}'] if args.seed else [])
    plot = logs = None
    if soak is not None:
        parts.append('soak')
        stem = str(Path(DEFAULT_OUT if out is None else out).with_suffix(''))
        plot, logs = f'{stem}-soak.png', f'{stem}-soak-logs'
    command = ' '.join(words)
    logger = logging.getLogger('chase_planner.bench')
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter('  %(message)s'))
    saved = logger.level, logger.propagate
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    logger.propagate = False
    try:
        started = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
        t0 = time.monotonic()
        result = run_reliability(quick=args.quick, parts=parts, seed=args.seed,
                                 main=getattr(args, 'chase_main', None),
                                 soak_minutes=soak or 0.0, plot=plot, soak_logs=logs)
        seconds = time.monotonic() - t0
    finally:
        logger.removeHandler(handler)
        logger.level, logger.propagate = saved
    make = ' (`make reliability RELIABILITY_ARGS=--update-docs`)' if args.update_docs else ''
    text = (HEADER.format(command=command, make=make) + to_markdown(result)
            + f'\nMeasured {started} by `{command}` ({seconds:.0f} s).\n')
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1, default=str), encoding='utf-8')
    if args.update_docs and out.is_file():
        text += kept_soak(out.read_text(encoding='utf-8'))
    if out is None:
        sys.stdout.write(text)
        return 0
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding='utf-8')
    print(f'wrote {out}', file=sys.stderr)
    return 0
