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
One-off cutter: the real recorded tracks of config/tracks from their public sources.

config/tracks/README.md names each source (repository, commit, path, licence); with the three
source files at hand (``git show COMMIT:PATH > FILE`` in a clone of each repository)::

    python3 tools/cut_tracks.py NYHarbor_2020_06_30_first_hour.csv cerknicko-jezero.gpx \
        O_ASSEN-gps-2018.csv.gz config/tracks

Each cut keeps the source's own rows (CSV) or points (GPX) unchanged, in their order:

* ``staten_island_ferry.csv``: the rows of MMSI 367000190 (JOHN F KENNEDY, a Staten Island
  ferry) of the Marine Cadastre AIS hour, with the source's header.
* ``cerknica_walk.gpx``: the track ``ACTIVE LOG #2`` of the GPX file (a walk, about 1.2 m/s).
* ``oystercatcher_assen.csv``: the rows of individual 5515851 whose timestamp falls on
  2018-06-13 (UTC), with the source's header.

It needs gpxpy (a dependency of chase_planner) and nothing else.
"""

import csv
import gzip
import io
from pathlib import Path
import sys

import gpxpy
import gpxpy.gpx

FERRY_MMSI = '367000190'
WALK_TRACK = 'ACTIVE LOG #2'
BIRD, BIRD_DAY = '5515851', '2018-06-13'


def _rows(text: str, keep) -> str:
    """Return the CSV ``text`` with only its header and the rows ``keep`` accepts."""
    lines = text.splitlines(keepends=True)
    header = next(csv.reader([lines[0]]))
    out = [lines[0]]
    for line in lines[1:]:
        row = dict(zip(header, next(csv.reader([line]))))
        if keep(row):
            out.append(line)
    return ''.join(out)


def main(argv) -> int:
    """Cut the three tracks; return the exit code."""
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    ais, walk, bird, out = (Path(a) for a in argv)
    out.mkdir(parents=True, exist_ok=True)
    text = ais.read_text(encoding='utf-8')
    (out / 'staten_island_ferry.csv').write_text(
        _rows(text, lambda r: r['MMSI'] == FERRY_MMSI), encoding='utf-8')
    gpx = gpxpy.parse(walk.read_text(encoding='utf-8'))
    cut = gpxpy.gpx.GPX()
    cut.creator = gpx.creator
    cut.tracks = [t for t in gpx.tracks if t.name == WALK_TRACK]
    (out / 'cerknica_walk.gpx').write_text(cut.to_xml(version='1.0'), encoding='utf-8')
    text = io.TextIOWrapper(gzip.open(bird), encoding='utf-8').read()
    (out / 'oystercatcher_assen.csv').write_text(
        _rows(text, lambda r: r['individual-local-identifier'] == BIRD
              and r['timestamp'].startswith(BIRD_DAY)), encoding='utf-8')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
