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

"""map_server YAML maps: map_io's pixel rules, PGM and PNG with alpha, bad files, the house."""

import math
from pathlib import Path

from chase_planner import cli
from chase_planner.core.grid import occupied_mask
from chase_planner.core.params import GridOptions
from chase_planner.errors import MapError
from chase_planner.io.maps import find_map, load_map
from chase_planner.io.nav2_map import grid_of_image, read_map_yaml
import numpy as np
from PIL import Image
import pytest
import shapely
from shapely.ops import unary_union

MAPS = Path(__file__).resolve().parent.parent / 'config' / 'maps'


def write(tmp_path, pixels, kind, name='m.png', **keys):
    """Write an image of Pillow mode ``kind`` and its YAML; return the YAML path."""
    Image.fromarray(np.asarray(pixels, dtype=np.uint8), mode=kind).save(tmp_path / name)
    doc = {'image': name, 'resolution': 0.5, 'origin': '[0.0, 0.0, 0.0]', 'negate': 0,
           'occupied_thresh': 0.65, 'free_thresh': 0.25}
    doc.update(keys)
    text = ''.join(f'{k}: {v}\n' for k, v in doc.items())
    (tmp_path / 'm.yaml').write_text(text)
    return tmp_path / 'm.yaml'


def values(path):
    return grid_of_image(read_map_yaml(path)).data[0].tolist()


# The table, from nav2_map_server's map_io.cpp (loadMapFromFile): shade = mean of R, G, B
# (trinary with an alpha channel: R, G, B and alpha) / 255; occ = shade if negate else
# 1 - shade; trinary: occ > occupied -> 100, occ < free -> 0, else -1 (strict both ways);
# scale: not opaque -> -1, else as trinary but between -> rint((occ - free) / (occ - free) * 100);
# raw: round(shade * 255) if in 0..100 else -1 (negate unused).
GREY = [
    # grey, negate, mode, occupied, free, value
    (0, 0, 'trinary', 0.65, 0.25, 100),
    (255, 0, 'trinary', 0.65, 0.25, 0),
    (254, 0, 'trinary', 0.65, 0.196, 0),      # map_saver's free
    (205, 0, 'trinary', 0.65, 0.196, -1),     # map_saver's unknown: occ 0.19608 > 0.196
    (128, 0, 'trinary', 0.65, 0.25, -1),
    (0, 1, 'trinary', 0.65, 0.25, 0),         # negate: black is free
    (255, 1, 'trinary', 0.65, 0.25, 100),
    (51, 0, 'trinary', 0.8, 0.25, -1),        # occ == 0.8 exactly: not > 0.8
    (50, 0, 'trinary', 0.8, 0.25, 100),
    (204, 0, 'trinary', 0.65, 0.1, -1),       # occ 0.2: not < 0.1
    (0, 0, 'scale', 0.65, 0.25, 100),
    (255, 0, 'scale', 0.65, 0.25, 0),
    (128, 0, 'scale', 0.65, 0.25, 62),        # (0.49804 - 0.25) / 0.4 * 100 = 62.01
    (100, 0, 'scale', 0.65, 0.25, 89),        # (0.60784 - 0.25) / 0.4 * 100 = 89.46
    (128, 1, 'scale', 0.65, 0.25, 63),        # occ = 0.50196: 63.0
    (0, 0, 'raw', 0.65, 0.25, 0),
    (37, 0, 'raw', 0.65, 0.25, 37),
    (37, 1, 'raw', 0.65, 0.25, 37),           # raw ignores negate
    (100, 0, 'raw', 0.65, 0.25, 100),
    (101, 0, 'raw', 0.65, 0.25, -1),
    (255, 0, 'raw', 0.65, 0.25, -1),
]


@pytest.mark.parametrize('suffix', ['pgm', 'png'])
@pytest.mark.parametrize('grey, negate, mode, occ, free, value', GREY)
def test_grey_pixels_as_map_io(tmp_path, suffix, grey, negate, mode, occ, free, value):
    path = write(tmp_path, [[grey]], 'L', f'm.{suffix}', negate=negate, mode=mode,
                 occupied_thresh=occ, free_thresh=free)
    assert values(path) == [value]


RGBA = [
    # (r, g, b, a), mode, value
    ((0, 0, 0, 255), 'trinary', 100),       # mean (0 + 0 + 0 + 255) / 4: occ 0.75
    ((255, 255, 255, 255), 'trinary', 0),
    ((255, 255, 255, 0), 'trinary', -1),    # mean 191.25: occ 0.25, not < 0.25
    ((0, 0, 0, 0), 'trinary', 100),         # transparent black: occ 1
    ((60, 60, 60, 255), 'trinary', -1),     # mean 108.75: occ 0.5735
    ((0, 0, 0, 254), 'scale', -1),          # scale: not opaque is unknown
    ((0, 0, 0, 255), 'scale', 100),         # scale does not average the alpha
    ((128, 128, 128, 255), 'scale', 62),
    ((40, 0, 0, 255), 'raw', 13),           # raw: mean of R, G, B = 13.33
]


@pytest.mark.parametrize('rgba, mode, value', RGBA)
def test_png_with_alpha_as_map_io(tmp_path, rgba, mode, value):
    path = write(tmp_path, [[rgba]], 'RGBA', mode=mode)
    assert values(path) == [value]


@pytest.mark.parametrize('rgb, value', [((255, 0, 0), 100), ((0, 255, 255), -1),
                                        ((255, 255, 0), -1), ((250, 250, 250), 0)])
def test_png_rgb_is_the_mean_of_the_channels(tmp_path, rgb, value):
    assert values(write(tmp_path, [[rgb]], 'RGB')) == [value]


def test_grey_with_alpha_png(tmp_path):
    path = write(tmp_path, [[(0, 255), (255, 0)]], 'LA')
    assert values(path) == [100, -1]


def test_image_row_zero_is_the_top(tmp_path):
    """The top image row becomes the last grid row; origin and resolution place the cells."""
    path = write(tmp_path, [[0, 255, 255], [255, 255, 255]], 'L', resolution=2.0,
                 origin='[10.0, -4.0, 0.0]')
    grid = grid_of_image(read_map_yaml(path))
    assert grid.data.tolist() == [[0, 0, 0], [100, 0, 0]]
    (poly,) = load_map(path).polygons()
    assert poly.bounds == (10.0, -2.0, 12.0, 0.0)


def test_yaw_and_negate_bool(tmp_path):
    path = write(tmp_path, [[255, 255]], 'L', origin=f'[1.0, 2.0, {math.pi / 2}]',
                 negate='true', resolution=1.0)
    (poly,) = load_map(path).polygons()
    assert np.allclose(poly.bounds, (0.0, 2.0, 1.0, 4.0))


def test_grid_options_apply(tmp_path):
    path = write(tmp_path, [[128, 100, 0]], 'L', mode='scale')     # 62, 89, 100
    area = [sum(p.area for p in load_map(path, grid=GridOptions(grid_threshold=t)).polygons())
            for t in (50, 65, 95)]
    assert area == [0.75, 0.5, 0.25]
    unknown = write(tmp_path, [[128]], 'L')
    assert len(load_map(unknown).polygons()) == 1
    assert load_map(unknown, grid=GridOptions(grid_unknown_is_obstacle=False)).polygons() == []


@pytest.mark.parametrize('change, word', [
    ({'resolution': None}, "'resolution'"),
    ({'image': None}, "'image'"),
    ({'negate': None}, "'negate'"),
    ({'free_thresh': None}, "'free_thresh'"),
    ({'resolution': -0.05}, 'resolution'),
    ({'resolution': 0}, 'resolution'),
    ({'origin': '[0.0, 0.0]'}, 'origin'),
    ({'origin': '[0.0, .nan, 0.0]'}, 'origin'),
    ({'mode': 'ternary'}, 'mode'),
    ({'occupied_thresh': 1.5}, 'occupied_thresh'),
    ({'image': 'missing.pgm'}, 'does not exist'),
    ({'image': 'junk.pgm'}, 'does not decode'),
    ({'scenario': '{chaser: [1.0]}'}, 'scenario'),
])
def test_bad_map_is_one_line(tmp_path, change, word):
    (tmp_path / 'junk.pgm').write_bytes(b'P5\n this is not an image')
    path = write(tmp_path, [[0]], 'L', 'm.pgm')
    text = path.read_text().splitlines()
    keep = [line for line in text if line.split(':')[0] not in change]
    keep += [f'{k}: {v}' for k, v in change.items() if v is not None]
    path.write_text('\n'.join(keep) + '\n')
    with pytest.raises(MapError, match=word) as info:
        load_map(path)
    assert '\n' not in str(info.value)


def test_bad_map_at_the_command_line_exits_2(tmp_path, capsys):
    path = write(tmp_path, [[0]], 'L', resolution=-1.0)
    assert cli.main(['sim', '--map', str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and 'resolution' in err[-1]


def test_house_map():
    """The committed floor plan: found by name, exactly its occupied cells, starts free."""
    path = find_map('house')
    assert path.name == 'house.yaml'
    md = load_map(path)
    grid = grid_of_image(read_map_yaml(path))
    assert (grid.width, grid.height) == (596, 397)
    mask = occupied_mask(grid)
    assert int(mask.sum()) == 20825
    union = unary_union(md.polygons())
    assert math.isclose(union.area, 20825 * 0.05 ** 2, rel_tol=1e-9)
    for p in (md.scenario.chaser, md.scenario.target):
        assert not union.intersects(shapely.Point(p).buffer(0.3))
    assert md.scenario.bounds == (0.0, 0.0, 29.8, 19.85)
