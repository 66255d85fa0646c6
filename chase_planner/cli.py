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
The ``chase`` command line: simulate, replay, plot, benchmark, demo.

Each subcommand lives in ``chase_planner/commands/<name>.py`` and provides ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``. A subcommand raises :class:`UsageError` for
bad arguments or input; ``main`` turns it into one line on stderr and exit code 2. Any other
exception is a bug: it is printed with its traceback and the exit code is 1.
"""

import argparse
import importlib
import logging
import os
import sys
from typing import List, Optional

from chase_planner.errors import UsageError

#: subcommand name -> module under chase_planner.commands
SUBCOMMANDS = {
    'sim': 'sim',
    'bench': 'bench',
    'reliability': 'reliability',
    'replay': 'replay',
    'plot': 'plot',
    'demo': 'demo',
    'bag-repair': 'bag_repair',
}


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors exit 2 with one line (no usage dump)."""

    def error(self, message: str) -> None:
        raise UsageError(f'{self.prog}: {message}')


def _available():
    for name, module in SUBCOMMANDS.items():
        try:
            yield name, importlib.import_module(f'chase_planner.commands.{module}')
        except ModuleNotFoundError as exc:
            if exc.name != f'chase_planner.commands.{module}':
                raise


def build_parser() -> argparse.ArgumentParser:
    """Build the parser with every installed subcommand."""
    parser = _Parser(prog='chase', description=__doc__.strip().splitlines()[0])
    parser.add_argument('-v', '--verbose', action='store_true', help='log at INFO level')
    # a command that runs other commands in this process (chase reliability) gets main this way
    parser.set_defaults(chase_main=main)
    sub = parser.add_subparsers(dest='command', required=True, parser_class=_Parser)
    for name, module in _available():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Run the ``chase`` command; return its exit code."""
    try:
        args = build_parser().parse_args(argv)
        logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                            format='%(levelname)s %(name)s: %(message)s')
        return int(args.run(args) or 0)
    except UsageError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:    # the reader went away (``chase sim ... | head``)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == '__main__':
    sys.exit(main())
