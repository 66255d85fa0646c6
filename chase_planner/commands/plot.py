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

"""``chase plot BAG_OR_TRACE -o FILE.png``: draw a recorded or simulated chase."""

import argparse
from pathlib import Path
import sys
from typing import Any, Tuple

from chase_planner.errors import UsageError

HELP = 'draw a chase (a bag directory or a trace file) as a PNG like Figs. 6-8 of the paper'


def _size(text: str) -> Tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not WIDTHxHEIGHT, e.g. 800x600')
    if not (100 <= w <= 8000 and 100 <= h <= 8000):
        raise argparse.ArgumentTypeError(f'{text!r}: each side must be 100..8000 pixels')
    return w, h


def _datum(trace: Any, src: Path) -> Any:
    """Return the map frame of a trace's ``datum`` (None without one), checked."""
    from chase_planner.core.geo import LocalFrame

    datum = trace.get('datum')
    if datum is None:
        return None
    try:
        if not isinstance(datum, list) or len(datum) != 2 or any(
                isinstance(v, bool) for v in datum):
            raise ValueError('must be [latitude, longitude]')
        return LocalFrame(*datum)
    except (TypeError, ValueError) as exc:
        raise UsageError(f'{src}: datum {datum!r}: {exc}') from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the subcommand's arguments.

    :param parser: the subcommand's parser
    """
    parser.add_argument('source', help='a bag directory or a trace file (chase sim --trace)')
    parser.add_argument('-o', '--output', required=True, help='the PNG file to write')
    parser.add_argument('--map', default=None,
                        help='GeoJSON or map_server YAML map whose obstacles to draw (for a '
                        'trace; a bag has them)')
    parser.add_argument('--title', default=None, help='figure title')
    parser.add_argument('--size', type=_size, default=(800, 600),
                        help='WIDTHxHEIGHT in pixels (default 800x600)')


def run(args: argparse.Namespace) -> int:
    """
    Draw the figure.

    :param args: the parsed arguments
    :return: 0
    """
    from chase_planner.plotting import plot_trace

    src = Path(args.source)
    out = Path(args.output)
    if out.suffix.lower() != '.png':
        raise UsageError(f'output {out}: must end in .png')
    if not out.parent.is_dir():
        raise UsageError(f'output {out}: directory {out.parent} does not exist')
    if src.is_dir():
        if args.map:
            raise UsageError('--map is for trace files; a bag holds its obstacles')
        from chase_planner.io.run import load_run, obstacle_polygons, trace_from_run
        run = load_run(src)
        trace = trace_from_run(run)
        plot_trace(trace, obstacle_polygons(run), str(out), args.title, args.size)
        for note in run.notes:    # what a damaged bag lacked
            print(f'note: {note}', file=sys.stderr)
    elif src.is_file():
        from chase_planner.io.trace import read_trace
        trace = read_trace(src)
        polygons = []
        frame = _datum(trace, src)
        if args.map:
            from chase_planner.io.maps import load_map
            # a geographic map is projected about the trace's datum, as the chase was
            polygons = load_map(args.map, frame=frame).polygons()
        plot_trace(trace, polygons, str(out), args.title, args.size)
    else:
        raise UsageError(f'{src}: no such bag directory or trace file')
    print(f'{out}: {trace["method"]}, {len(trace["ticks"]) - 1} ticks, {trace["outcome"]}')
    return 0
