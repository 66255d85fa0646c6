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
``chase bench``: run the benchmarks of :mod:`chase_planner.bench`; numbers, never timed asserts.

The report goes where it is told: ``--out FILE`` (default ``./chase-bench.md``, the method
plots beside it) or ``--out -`` (stdout, no plots). Only ``--update-docs`` rewrites the
committed report: docs/benchmarks.md, docs/benchmarks-methods.md and the plots in docs/.
Progress lines (part, scenario, counts) go to stderr; the nodes log at WARN meanwhile
(``chase -v bench`` leaves their logs alone).

Sizes: the full run (the committed figures), ``--quick`` (under a minute for every part) and
``--tiny`` (seconds per part: a smoke test of every part, which ``make test`` runs; its figures
are not measurements). A part that fails does not stop the others: its section says that it
failed and why, and the report is still written. A run that a method cannot do (a grid too large
for ``dstar_lite``, a run over its time limit) is a row of its part that says so.

Exit code: 0 when every part completed, 1 when a part failed (its section says why; the other
parts are in the report), 2 for bad arguments, 130 on Ctrl-C (the finished parts are kept).
"""

import argparse
import importlib
import logging
from pathlib import Path
import sys
import time
from typing import Any, Dict, Iterator, List, Optional

from chase_planner.errors import UsageError

__all__ = ['DEFAULT_OUT', 'FAILED', 'HELP', 'PARTS', 'add_arguments', 'command_line',
           'docs_dir', 'read_sections', 'run']

HELP = ('run the benchmarks; report to ./chase-bench.md (--out FILE or -, --update-docs); '
        'exit 1 when a part failed (its section says why)')

#: part -> (module, run function, markdown function)
PARTS = {
    'core': ('chase_planner.bench.core', 'run_core_bench', 'to_markdown'),
    'nodes': ('chase_planner.bench.nodes', 'run_node_bench', 'to_markdown'),
    'recorder': ('chase_planner.bench.recorder', 'run_recorder_bench', 'to_markdown'),
    'methods': ('chase_planner.bench.methods', 'run_methods_bench', 'to_markdown'),
    'geo': ('chase_planner.bench.geo', 'run_geo_bench', 'to_markdown'),
    'grids': ('chase_planner.bench.grids', 'run_grid_bench', 'to_markdown'),  # occupancy grids
    # intercept none vs lead (docs/design.md section 13)
    'intercept': ('chase_planner.bench.intercept', 'run_intercept_bench', 'to_markdown'),
    'fleet': ('chase_planner.bench.fleet', 'run_fleet_bench', 'to_markdown'),
    # recorded tracks as targets (docs/design.md section 19)
    'tracks': ('chase_planner.bench.tracks', 'run_track_bench', 'to_markdown'),
    # exact pursuit: visibility against Shortest Leap per tick (docs/design.md section 20)
    'exact': ('chase_planner.bench.exact', 'run_exact_bench', 'to_markdown'),
    # the laser scanner (docs/design.md section 21)
    'lidar': ('chase_planner.bench.lidar', 'run_lidar_bench', 'to_markdown'),
    # bodies judged by IR-SIM, an outside simulator (docs/design.md section 23)
    'irsim': ('chase_planner.bench.irsim', 'run_irsim_bench', 'to_markdown'),
    # no map: the chase seen by IR-SIM's own lidar (docs/design.md section 27)
    'irsim_lidar': ('chase_planner.bench.irsim_lidar', 'run_irsim_lidar_bench', 'to_markdown'),
}
#: the report when neither --out nor --update-docs is given (ignored by git)
DEFAULT_OUT = 'chase-bench.md'
#: the committed reports in docs/ that --update-docs rewrites
DOCS_REPORT = 'benchmarks.md'
DOCS_METHODS_REPORT = 'benchmarks-methods.md'
DOCS_FIGURES = 'bench_methods_'

MARK = '<!-- chase bench: {} -->'
#: the first line of the section of a part that failed
FAILED = '**Not measured: the {part} part failed.**'
HEADER = ('# Benchmarks\n\nWritten by `{command}`{make}; `--core`, `--nodes`, `--recorder`, '
          '`--methods`, `--geo`, `--grids`, `--intercept`, `--fleet`, `--tracks`, `--exact`, '
          '`--lidar`, `--irsim`, `--irsim_lidar` re-run one part and keep the others, `--quick` '
          'is a short run, `--tiny` a smoke test, and the line under each part names the command '
          'that measured it. Compare ratios measured in one run: absolute times drift on these '
          'shared 2-core machines.\n\n'
          'A part that fails does not stop the others: its section reads "Not measured: the '
          '... part failed." with the error, and `chase bench` exits 1. A run that a method '
          'cannot do (it refuses the world, as `dstar_lite` refuses a grid of more than '
          '4,000,000 cells, or it goes over the wall-clock limit of a run) is left out of its '
          "part's statistics and counted: the method's capture cell reads `1/1, **2 not run**` "
          '(one capture in the one run done, two runs not done), and a table "Runs not done" '
          'gives the scenario, the method, the count and the reason.\n')


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the part selectors and the output options."""
    for part in PARTS:
        p.add_argument(f'--{part}', action='store_true', help=f'run the {part} benchmark')
    size = p.add_mutually_exclusive_group()
    size.add_argument('--quick', action='store_true',
                      help='fewer seeds, steps and ticks (a run of minutes, not hours)')
    size.add_argument('--tiny', action='store_true',
                      help='the smallest run of every part, a smoke test (make test runs it); '
                      'its figures are not measurements')
    p.add_argument('--out', default=None, metavar='FILE',
                   help=f'report file (default ./{DEFAULT_OUT}, the method plots beside it); '
                   '- for stdout (no plots)')
    p.add_argument('--update-docs', action='store_true',
                   help=f'rewrite the committed docs/{DOCS_REPORT}, docs/{DOCS_METHODS_REPORT} '
                   'and plots (make bench-docs)')


def docs_dir() -> Path:
    """Return the docs/ directory of the source tree (``--update-docs`` rewrites it)."""
    return Path(__file__).resolve().parents[2] / 'docs'


def command_line(args: argparse.Namespace) -> str:
    """Return the ``chase bench`` command that ``args`` stand for, as a report names it."""
    words = ['chase bench']
    if getattr(args, 'update_docs', False):
        words.append('--update-docs')
    words += [f'--{p}' for p in PARTS if getattr(args, p, False)]
    if args.quick:
        words.append('--quick')
    if getattr(args, 'tiny', False):
        words.append('--tiny')
    if args.out is not None:
        words.append(f'--out {args.out}')
    return ' '.join(words)


def read_sections(path: Path) -> dict:
    """Return the parts already in a report, keyed by part name."""
    found = {}
    if path.exists():
        text = path.read_text(encoding='utf-8')
        for part in PARTS:
            start = text.find(MARK.format(part))
            if start < 0:
                continue
            ends = [text.find(MARK.format(p), start + 1) for p in PARTS]
            ends = [e for e in ends if e > start]
            found[part] = text[start:min(ends) if ends else len(text)].rstrip() + '\n'
    return found


def _report_path(args: argparse.Namespace) -> Optional[Path]:
    """Return the report file (None: stdout); refuse --out together with --update-docs."""
    if getattr(args, 'update_docs', False):
        if args.out is not None:
            raise UsageError('--update-docs writes docs/; it takes no --out')
        docs = docs_dir()
        if not (docs / DOCS_REPORT).is_file():
            raise UsageError(f'--update-docs: no {docs / DOCS_REPORT} (run it in a source '
                             'checkout)')
        return docs / DOCS_REPORT
    out = args.out if args.out is not None else DEFAULT_OUT
    return None if out == '-' else Path(out)


def _part_kwargs(part: str, args: argparse.Namespace, out: Optional[Path],
                 command: str) -> Dict[str, Any]:
    """Return the keyword arguments of a part's run function."""
    kwargs: Dict[str, Any] = {'quick': args.quick}
    if getattr(args, 'tiny', False):
        kwargs['tiny'] = True
    if part == 'methods':
        if getattr(args, 'update_docs', False):
            kwargs.update(out_dir=str(out.parent), figures=DOCS_FIGURES,
                          report=DOCS_METHODS_REPORT)
        elif out is not None:
            kwargs.update(out_dir=str(out.parent), figures=f'{out.stem}-methods-')
        kwargs['command'] = command
    if part == 'exact':
        kwargs['command'] = command
    if part in ('nodes', 'fleet') and getattr(args, 'verbose', False):
        kwargs['node_logs'] = True
    return kwargs


class _Progress:
    """Print the benchmarks' progress lines (INFO of ``chase_planner.bench``) to stderr."""

    def __enter__(self) -> '_Progress':
        self.logger = logging.getLogger('chase_planner.bench')
        self.handler = logging.StreamHandler(sys.stderr)
        self.handler.setFormatter(logging.Formatter('  %(message)s'))
        self.saved = (self.logger.level, self.logger.propagate)
        self.logger.addHandler(self.handler)
        self.logger.setLevel(logging.INFO)
        self.logger.propagate = False
        return self

    def __exit__(self, *exc: object) -> None:
        self.logger.removeHandler(self.handler)
        self.logger.level, self.logger.propagate = self.saved


def _modules(chosen: List[str]) -> Iterator[tuple]:
    """Yield (part, module) for each chosen part whose module this version has."""
    for part in chosen:
        module = PARTS[part][0]
        try:
            yield part, importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
            print(f'{part}: not available in this version', file=sys.stderr)


def _write(out: Optional[Path], sections: Dict[str, str], header: str) -> None:
    text = '\n'.join([header] + [sections[p] for p in PARTS if p in sections])
    if out is None:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding='utf-8')


def _failed_section(part: str, exc: BaseException) -> str:
    """Return the report section of a part that raised ``exc``: what failed and why."""
    why = ' '.join(str(exc).split()) or 'no message'
    return (f'## {part}\n\n{FAILED.format(part=part)} It stopped with '
            f'{type(exc).__name__}: {why}\n\nThe other parts are unaffected; '
            f'`chase -v bench --{part}` re-runs this one with the logs.\n')


def _size(args: argparse.Namespace) -> str:
    if getattr(args, 'tiny', False):
        return ' tiny'
    return ' quick' if args.quick else ''


def run(args: argparse.Namespace) -> int:
    """
    Run the selected parts (all when none is named) and write the report.

    :returns: 0 when every part completed, 1 when one failed (its section says why).
    """
    chosen = [p for p in PARTS if getattr(args, p)] or list(PARTS)
    out = _report_path(args)
    command = command_line(args)
    make = ' (`make bench-docs`)' if getattr(args, 'update_docs', False) else ''
    header = HEADER.format(command=command, make=make)
    sections = read_sections(out) if out is not None else {}
    failed = []
    with _Progress():
        for k, (part, mod) in enumerate(_modules(chosen), 1):
            _, fn, md = PARTS[part]
            print(f'chase bench: {part} ({k}/{len(chosen)}){_size(args)} ...',
                  file=sys.stderr, flush=True)
            started = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
            t0 = time.monotonic()
            try:
                result = getattr(mod, fn)(**_part_kwargs(part, args, out, command))
                section = getattr(mod, md)(result)
            except Exception as exc:  # noqa: B902 (a failed part is reported, never a traceback)
                section = _failed_section(part, exc)
                failed.append(part)
                print(f'chase bench: {part} failed: {type(exc).__name__}: '
                      f'{" ".join(str(exc).split())}', file=sys.stderr, flush=True)
            seconds = time.monotonic() - t0
            verb = 'Tried' if part in failed else 'Measured'
            sections[part] = (f'{MARK.format(part)}\n{section.rstrip()}\n\n'
                              f'{verb} {started} by `{command}` ({seconds:.0f} s).\n')
            if part not in failed:
                print(f'chase bench: {part} done in {seconds:.0f} s', file=sys.stderr,
                      flush=True)
            if out is not None:  # each finished part is kept even if a later one fails
                _write(out, sections, header)
    if out is None:
        _write(None, sections, header)
    else:
        print(f'wrote {out}', file=sys.stderr)
    if failed:
        print(f'chase bench: {len(failed)} part(s) failed: {", ".join(failed)} (see their '
              'sections)', file=sys.stderr)
        return 1
    return 0
