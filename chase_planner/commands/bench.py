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

"""``chase bench``: the benchmarks, written to docs/benchmarks.md (never timed asserts)."""

import argparse
import importlib
from pathlib import Path
import sys
import time

HELP = 'run the benchmarks and write docs/benchmarks.md'

#: part -> (module, run function, markdown function)
PARTS = {
    'core': ('chase_planner.commands.core_bench', 'run_core_bench', 'to_markdown'),
    'nodes': ('chase_planner.commands.node_bench', 'run_node_bench', 'to_markdown'),
    'recorder': ('chase_planner.commands.recorder_bench', 'run_recorder_bench', 'to_markdown'),
    'methods': ('chase_planner.bench.methods', 'run_methods_bench', 'to_markdown'),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the part selectors."""
    for part in PARTS:
        p.add_argument(f'--{part}', action='store_true', help=f'run the {part} benchmark')
    p.add_argument('--quick', action='store_true', help='fewer seeds and ticks')
    p.add_argument('--out', default='docs/benchmarks.md', help='report file')


MARK = '<!-- chase bench: {} -->'
HEADER = ('# Benchmarks\n\nWritten by `chase bench` (`make bench`; `--core`, `--nodes`, '
          '`--recorder`, `--methods` re-run one part and keep the others, `--quick` for a '
          'short run). Compare ratios measured in one run: absolute times drift on these '
          'shared 2-core machines.\n')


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


def run(args: argparse.Namespace) -> int:
    """Run the selected parts (all when none is named) and write the report."""
    chosen = [p for p in PARTS if getattr(args, p)] or list(PARTS)
    out = Path(args.out)
    sections = read_sections(out)
    command = f'chase bench {" ".join(sys.argv[2:])}'.rstrip()
    for part in chosen:
        module, fn, md = PARTS[part]
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
            print(f'{part}: not available in this version', file=sys.stderr)
            continue
        print(f'running the {part} benchmark ...', file=sys.stderr, flush=True)
        kwargs = {'quick': args.quick}
        if part == 'methods':
            kwargs['out_dir'] = str(Path(args.out).parent)
        started = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
        result = getattr(mod, fn)(**kwargs)
        section = getattr(mod, md)(result)
        print(section)
        sections[part] = (f'{MARK.format(part)}\n{section.rstrip()}\n\n'
                          f'Measured {started} by `{command}`.\n')
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text('\n'.join([HEADER] + [sections[p] for p in PARTS if p in sections]),
                       encoding='utf-8')
    print(f'wrote {out}', file=sys.stderr)
    return 0
