#!/usr/bin/env python3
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
One-off: convert the house floor plan of rtb-data into ``config/maps/house.yaml`` + ``.pgm``.

Source: the PyPI package ``rtb-data`` 2.0.0 (data files of Peter Corke's Robotics Toolbox for
Python; MIT licence, copyright Peter Corke), file ``rtbdata/data/house.mat``: the MATLAB matrix
``floorplan`` (397 x 596, 1 = occupied, 0 = free, matrix row 0 = the bottom of the plan as the
toolbox draws it) and the struct ``places`` of named room points ``[column, row]``.
The package is NOT a dependency of this project; fetch it by hand into a scratch folder:

    pip download --no-deps -d /tmp/rtb rtb-data==2.0.0
    cd /tmp/rtb && python -m zipfile -e rtb_data-2.0.0-py3-none-any.whl .
    python tools/make_grid_map.py /tmp/rtb/rtbdata/data/house.mat

The conversion is exact, cell for cell: no crop, no resampling. Occupied cells become black
pixels (0), free cells 254 (as map_saver writes them); image row 0 is the top of the plan, so the
matrix rows are written last row first. The toolbox gives no cell size: 0.05 m per cell is
chosen here (the plan is then 29.8 m x 19.85 m, walls 0.15-0.25 m thick, doors about 0.8 m).
The scenario member (this package's extension; map_server ignores the key) puts the chaser in
the toolbox's ``living`` place and the target in ``br1`` (bedroom 1), both free cells.
"""

import argparse
from pathlib import Path
import sys

import numpy as np
from PIL import Image
from scipy.io import loadmat

RESOLUTION = 0.05
CHASER_PLACE = 'living'
TARGET_PLACE = 'br1'

YAML = """\
# Nav2 map_server map of the house floor plan of the PyPI package rtb-data 2.0.0
# (Robotics Toolbox for Python data files, MIT licence, copyright Peter Corke),
# rtbdata/data/house.mat 'floorplan', 596 x 397 cells, converted cell for cell by
# tools/make_grid_map.py; the cell size (0.05 m) is our choice, the toolbox gives none.
image: house.pgm
mode: trinary
resolution: {res}
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.25
# chase_planner's scenario (map_server ignores this key): chaser in the toolbox's
# '{chaser_place}' place, target in '{target_place}', the target stays in the plan's extent
scenario:
  chaser: [{cx}, {cy}]
  target: [{tx}, {ty}]
  bounds: [0.0, 0.0, {w}, {h}]
"""


def main() -> int:
    """Write config/maps/house.yaml and house.pgm from rtb-data's house.mat."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('mat', help="rtb-data's rtbdata/data/house.mat")
    parser.add_argument('--out', default=str(Path(__file__).resolve().parents[1] / 'config'
                                             / 'maps'), help='folder to write into')
    args = parser.parse_args()
    m = loadmat(args.mat)
    plan = np.asarray(m['floorplan'], dtype=np.uint8)
    places = m['places'][0, 0]

    def where(name: str) -> tuple:
        col, row = (int(v) for v in places[name].ravel())
        if plan[row, col]:
            raise SystemExit(f'place {name} is not a free cell')
        return (round((col + 0.5) * RESOLUTION, 6), round((row + 0.5) * RESOLUTION, 6))

    (cx, cy), (tx, ty) = where(CHASER_PLACE), where(TARGET_PLACE)
    pixels = np.where(plan[::-1] == 1, 0, 254).astype(np.uint8)
    out = Path(args.out)
    Image.fromarray(pixels, mode='L').save(out / 'house.pgm')
    h, w = plan.shape
    (out / 'house.yaml').write_text(YAML.format(
        res=RESOLUTION, chaser_place=CHASER_PLACE, target_place=TARGET_PLACE,
        cx=cx, cy=cy, tx=tx, ty=ty, w=round(w * RESOLUTION, 6), h=round(h * RESOLUTION, 6)))
    print(f'wrote {out / "house.yaml"} and house.pgm: {w} x {h} cells, '
          f'{int(plan.sum())} occupied')
    return 0


if __name__ == '__main__':
    sys.exit(main())
