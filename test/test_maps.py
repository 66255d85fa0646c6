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

"""Map loading: clear errors that name the feature, make_valid repairs, scenario member."""

import json
import logging

from chase_planner.errors import MapError
from chase_planner.io.maps import load_map, parse_map
import pytest


def fc(*geoms, scenario=None, ids=None):
    doc = {'type': 'FeatureCollection', 'features': [
        {'type': 'Feature', 'properties': {'id': (ids or {}).get(i, f'ob{i}')}, 'geometry': g}
        for i, g in enumerate(geoms)]}
    if scenario is not None:
        doc['scenario'] = scenario
    return doc


def poly(*rings):
    return {'type': 'Polygon', 'coordinates': [list(map(list, r)) for r in rings]}


SQUARE = [(0, 0), (2, 0), (2, 2), (0, 2), (0, 0)]


@pytest.mark.parametrize('geom, match', [
    (poly([(0, 0), (float('nan'), 1), (1, 0), (0, 0)]), 'non-finite'),
    (poly([(0, 0), (float('inf'), 1), (1, 0), (0, 0)]), 'non-finite'),
    (poly([(0, 0), (1, 1), (0, 0)]), 'three distinct vertices'),
    (poly([(0, 0), (1, 0), (2, 0), (0, 0)]), 'make_valid leaves no area'),
    ({'type': 'LineString', 'coordinates': [[0, 0], [1, 1]]}, 'not Polygon or MultiPolygon'),
    (None, 'missing geometry'),
    (poly([(0, 0), ('a', 1), (1, 0), (0, 0)]), 'numbers'),
])
def test_bad_features_are_rejected_naming_index_and_id(geom, match):
    with pytest.raises(MapError, match=match) as exc:
        parse_map(fc(poly(SQUARE), geom))
    assert "feature 1 (id 'ob1')" in str(exc.value)


def test_bow_tie_is_repaired_with_make_valid_keeping_both_lobes(caplog):
    bow = poly([(0, 0), (2, 2), (2, 0), (0, 2), (0, 0)])
    with caplog.at_level(logging.WARNING):
        md = parse_map(fc(bow))
    f = md.features[0]
    assert f.repaired and len(f.polygons) == 2
    assert sum(p.area for p in f.polygons) == pytest.approx(2.0)   # buffer(0) would keep 1
    assert 'make_valid' in caplog.text and "id 'ob0'" in caplog.text


def test_holes_multipolygons_and_ids():
    hole = [(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5), (0.5, 0.5)]
    multi = {'type': 'MultiPolygon', 'coordinates': [
        [list(map(list, SQUARE))], [[[5, 5], [6, 5], [6, 6], [5, 5]]]]}
    md = parse_map(fc(poly(SQUARE, hole), multi, ids={0: 'rock'}))
    assert [f.id for f in md.features] == ['rock', 'ob1']
    assert md.features[0].polygons[0].area == pytest.approx(3.0)
    assert len(md.features[1].polygons) == 2
    assert len(md.polygons()) == 3


def test_scenario_member():
    md = parse_map(fc(poly(SQUARE), scenario={'chaser': [1, -1], 'target': [5, 5],
                                              'bounds': [-1, -2, 10, 10]}))
    assert md.scenario.chaser == (1.0, -1.0) and md.scenario.target == (5.0, 5.0)
    assert md.scenario.bounds == (-1.0, -2.0, 10.0, 10.0)
    with pytest.raises(MapError, match='bounds'):
        parse_map(fc(poly(SQUARE), scenario={'bounds': [0, 0, -1, 5]}))
    with pytest.raises(MapError, match='scenario.chaser'):
        parse_map(fc(poly(SQUARE), scenario={'chaser': [float('nan'), 0]}))


@pytest.mark.parametrize('text, match', [
    ('{', 'not valid JSON'),
    ('{"type": "Feature"}', 'not a GeoJSON FeatureCollection'),
    ('{"type": "FeatureCollection", "features": 3}', 'must be a list'),
    ('{"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": '
     '{"type": "Polygon", "coordinates": [[[0, 0], [NaN, 1], [1, 0], [0, 0]]]}}]}',
     'non-finite'),
])
def test_bad_files(tmp_path, text, match):
    f = tmp_path / 'm.geojson'
    f.write_text(text)
    with pytest.raises(MapError, match=match):
        load_map(f)


def test_not_utf8(tmp_path):
    f = tmp_path / 'm.geojson'
    f.write_bytes(b'\xff\xfe{"type": "FeatureCollection"}')
    with pytest.raises(MapError, match='not UTF-8'):
        load_map(f)


def test_missing_file(tmp_path):
    with pytest.raises(MapError, match='cannot read map'):
        load_map(tmp_path / 'nope.geojson')


def test_shipped_maps_load(tmp_path):
    from pathlib import Path
    maps = sorted((Path(__file__).resolve().parents[1] / 'config' / 'maps').glob('*.geojson'))
    assert len(maps) >= 14
    for m in maps:
        md = load_map(m)
        assert md.scenario is not None and md.scenario.chaser and md.scenario.target
        assert json.loads(m.read_text())['type'] == 'FeatureCollection'
