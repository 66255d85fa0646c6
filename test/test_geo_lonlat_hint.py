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

"""A map without a CRS that looks like longitude/latitude: still metres, but warned about."""

import copy
import json
import logging
from pathlib import Path

from chase_planner.cli import main
from chase_planner.io.maps import load_map
import pytest

MAPS = Path(__file__).resolve().parent.parent / 'config' / 'maps'
HARBOR = MAPS / 'boston_harbor.geojson'
LOGGER = 'chase_planner.io.geo_maps'


def _hints(caplog):
    return [r for r in caplog.records
            if r.levelno == logging.WARNING and 'EPSG:4326' in r.getMessage()]


def _write(tmp_path, name, doc) -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc), encoding='utf-8')
    return p


def _square(x, y, d):
    return {'type': 'Feature', 'properties': {'id': f'sq{x}'}, 'geometry': {
        'type': 'Polygon', 'coordinates': [[[x, y], [x + d, y], [x + d, y + d], [x, y + d],
                                            [x, y]]]}}


@pytest.mark.parametrize('path', sorted(MAPS.glob('*.geojson')), ids=lambda p: p.stem)
def test_no_committed_map_is_warned_about(path, caplog):
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        load_map(path)
    assert _hints(caplog) == []


@pytest.fixture(scope='module')
def harbor_doc():
    return json.loads(HARBOR.read_text(encoding='utf-8'))


def test_a_lonlat_harbour_without_its_crs_member_is_warned_about(
        harbor_doc, tmp_path, caplog, capsys):
    doc = copy.deepcopy(harbor_doc)
    del doc['crs']                      # as an RFC 7946 export writes it
    path = _write(tmp_path, 'rfc7946.geojson', doc)
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        md = load_map(path)
    hints = _hints(caplog)
    assert len(hints) == 1
    text = hints[0].getMessage()
    assert '\n' not in text and text.startswith(f'{path}: ')
    assert 'map_crs: EPSG:4326' in text and '0.16 x 0.1 units' in text
    # the rule stays: without a CRS the map is metres
    assert md.geo is None
    assert md.scenario.chaser == (-70.98, 42.32)
    # with the CRS named, no warning and a geographic map
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        md = load_map(path, 'EPSG:4326')
    assert _hints(caplog) == [] and md.geo is not None
    # chase sim says it once, and not with --map-crs EPSG:4326
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        assert main(['sim', '--map', str(path), '--max-ticks', '1']) == 0
        assert len(_hints(caplog)) == 1
        assert json.loads(capsys.readouterr().out)['datum'] is None
        assert main(['sim', '--map', str(path), '--map-crs', 'EPSG:4326', '--max-ticks',
                     '1']) == 0
        assert len(_hints(caplog)) == 1
        assert json.loads(capsys.readouterr().out)['datum'] == [42.32, -70.98]


@pytest.mark.parametrize('features, scenario, warned', [
    # tiny, in lon/lat range, nothing else: looks like lon/lat
    ([_square(7.5, 45.0, 0.01)], None, True),
    ([_square(-0.2, -0.1, 0.3), _square(0.3, 0.2, 0.2)], None, True),
    # a scenario with metre-sized distances makes it metric
    ([_square(0.2, 0.2, 0.3)], {'chaser': [0, 0], 'target': [4, 0]}, False),
    ([_square(0.2, 0.2, 0.3)], {'bounds': [-2, -2, 2, 2]}, False),
    # one unit or more across (in x or in y) is a metric map
    ([_square(0.0, 0.0, 1.0)], None, False),
    ([_square(5.0, 0.0, 0.5), _square(5.0, 11.5, 0.5)], None, False),
    # outside the longitude or latitude range
    ([_square(200.0, 0.0, 0.5)], None, False),
    ([_square(0.0, 95.0, 0.5)], None, False),
    ([_square(0.0, -90.3, 0.5)], None, False),
    # nothing to go by
    ([], None, False),
])
def test_the_rule(features, scenario, warned, tmp_path, caplog):
    doc = {'type': 'FeatureCollection', 'features': features}
    if scenario is not None:
        doc['scenario'] = scenario
    path = _write(tmp_path, 'm.geojson', doc)
    with caplog.at_level(logging.WARNING, logger=LOGGER):
        md = load_map(path)
    assert len(_hints(caplog)) == (1 if warned else 0)
    assert md.geo is None
