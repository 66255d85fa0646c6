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


def run(args: argparse.Namespace) -> int:
    """Run the selected parts (all when none is named) and write the report."""
    chosen = [p for p in PARTS if getattr(args, p)] or list(PARTS)
    sections = ['# Benchmarks', '',
                f'Command: `chase bench {" ".join(sys.argv[2:])}`'.rstrip() + ' '
                '(`make bench` runs `chase bench`). Ratios measured in one run; absolute '
                'times drift on shared 2-core machines.', '']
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
        result = getattr(mod, fn)(**kwargs)
        section = getattr(mod, md)(result)
        print(section)
        sections.append(section)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text('\n'.join(sections) + '\n', encoding='utf-8')
    print(f'wrote {out}', file=sys.stderr)
    return 0
