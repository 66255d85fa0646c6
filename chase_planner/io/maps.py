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
GeoJSON obstacle maps (docs/design.md section 5.4): loading, validation and repair.

A map is a FeatureCollection of Polygon / MultiPolygon features in the map frame (metres, x
east, y north), holes allowed, with an optional ``properties.id`` and an optional foreign member
``"scenario": {"chaser": [x, y], "target": [x, y], "bounds": [xmin, ymin, xmax, ymax]}``.
Every feature's rings go through ``chase_planner.core.obstacles`` (the same verdicts as the
obstacles topic and the bags): a bad feature is rejected with a message naming it (index and
id), self-intersections are repaired with ``make_valid`` and the repair is logged. A bad map
never yields a silently emptier world. A map with a ``crs`` member (or loaded with ``crs``) is
in longitude/latitude or a projected CRS and is first projected into the map frame
(:mod:`chase_planner.io.geo_maps`, docs/design.md section 11).
"""

from dataclasses import dataclass, replace
import json
import logging
import math
from pathlib import Path
import sys
from typing import Any, List, Mapping, Optional, Tuple, Union

from chase_planner.core.geo import LocalFrame
from chase_planner.core.geometry import MAX_COORDINATE, Point, shown
from chase_planner.core.obstacles import ObstacleError, polygons_from_rings
from chase_planner.errors import MapError
from chase_planner.io import geo_maps
from shapely.geometry import Polygon

_LOG = logging.getLogger(__name__)

__all__ = ['Feature', 'load_map', 'MapData', 'MapError', 'parse_map', 'Scenario']


@dataclass(frozen=True)
class Scenario:
    """A map's default chaser and target positions and the target's bounds."""

    chaser: Optional[Point] = None
    target: Optional[Point] = None
    bounds: Optional[Tuple[float, float, float, float]] = None


@dataclass(frozen=True)
class Feature:
    """One obstacle feature: its position in the file, its id and its valid polygons."""

    index: int
    id: str  # noqa: A003 (the GeoJSON name)
    polygons: Tuple[Polygon, ...]
    repaired: bool = False


@dataclass(frozen=True)
class MapData:
    """A loaded map."""

    features: Tuple[Feature, ...]
    scenario: Optional[Scenario] = None
    source: str = '<map>'
    #: a geographic map's CRS and map frame (None: the file was in the map frame, metres)
    geo: Optional[geo_maps.GeoRef] = None

    def polygons(self) -> List[Polygon]:
        """Return every obstacle polygon of the map."""
        return [p for f in self.features for p in f.polygons]


def _finite_xy(value: Any, what: str) -> Point:
    if (not isinstance(value, (list, tuple)) or len(value) < 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       for v in value[:2])):
        raise MapError(f'{what} must be [x, y] numbers, got {shown(value)}')
    try:
        x, y = float(value[0]), float(value[1])
    except OverflowError:             # an integer beyond the float range
        x = y = math.inf
    if not (math.isfinite(x) and math.isfinite(y)):
        raise MapError(f'{what} has a non-finite coordinate: {shown(value)}')
    if max(abs(x), abs(y)) > MAX_COORDINATE:
        raise MapError(f'{what} = {shown(value)} is outside the working range |x|, |y| <= '
                       f'{MAX_COORDINATE:g} m')
    return (x, y)


def _feature_polygons(geom: Any, name: str) -> Tuple[Tuple[Polygon, ...], bool]:
    if not isinstance(geom, Mapping):
        raise MapError(f'{name}: missing geometry')
    kind = geom.get('type')
    coords = geom.get('coordinates')
    if kind == 'Polygon':
        polys = [coords]
    elif kind == 'MultiPolygon':
        if not isinstance(coords, list) or not coords:
            raise MapError(f'{name}: MultiPolygon needs a non-empty coordinates list')
        polys = coords
    else:
        raise MapError(f'{name}: geometry type {shown(kind)} is not Polygon or MultiPolygon')
    out: List[Polygon] = []
    repaired = False
    for k, rings in enumerate(polys):
        part = name if kind == 'Polygon' else f'{name} part {k}'
        try:
            ps, rep = polygons_from_rings(rings, part)
        except ObstacleError as exc:
            raise MapError(str(exc)) from None
        if rep:
            _LOG.warning('%s: not a valid polygon; repaired with make_valid into %d polygon(s)',
                         part, len(ps))
        out.extend(ps)
        repaired = repaired or rep
    return tuple(out), repaired


def _scenario(obj: Any) -> Optional[Scenario]:
    if obj is None:
        return None
    if not isinstance(obj, Mapping):
        raise MapError('scenario must be an object with chaser, target and bounds')
    chaser = _finite_xy(obj['chaser'], 'scenario.chaser') if 'chaser' in obj else None
    target = _finite_xy(obj['target'], 'scenario.target') if 'target' in obj else None
    bounds = None
    if 'bounds' in obj:
        b = obj['bounds']
        if (not isinstance(b, list) or len(b) != 4
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and abs(v) <= sys.float_info.max and math.isfinite(v) for v in b)
                or b[0] >= b[2] or b[1] >= b[3]):
            raise MapError(f'scenario.bounds must be [xmin, ymin, xmax, ymax] finite with '
                           f'xmin < xmax and ymin < ymax, got {shown(b)}')
        bounds = (float(b[0]), float(b[1]), float(b[2]), float(b[3]))
    return Scenario(chaser, target, bounds)


def parse_map(obj: Any, source: str = '<map>') -> MapData:
    """
    Validate a GeoJSON FeatureCollection already parsed from JSON.

    :param obj: the parsed document.
    :param source: the file name, for messages.
    :raises MapError: naming the first bad feature (index and id).
    """
    if not isinstance(obj, Mapping) or obj.get('type') != 'FeatureCollection':
        raise MapError(f'{source}: not a GeoJSON FeatureCollection')
    feats = obj.get('features')
    if not isinstance(feats, list):
        raise MapError(f'{source}: "features" must be a list')
    out = []
    for i, f in enumerate(feats):
        if not isinstance(f, Mapping):
            raise MapError(f'{source}: feature {i} is not an object')
        props = f.get('properties') or {}
        fid = props.get('id', f.get('id', i)) if isinstance(props, Mapping) else f.get('id', i)
        fid = fid if isinstance(fid, str) else shown(fid)
        name = f'{source}: feature {i} (id {shown(fid)})'
        polys, repaired = _feature_polygons(f.get('geometry'), name)
        out.append(Feature(i, str(fid), polys, repaired))
    try:
        scenario = _scenario(obj.get('scenario'))
    except (KeyError, TypeError) as exc:
        raise MapError(f'{source}: bad scenario member: {exc}') from None
    except MapError as exc:
        raise MapError(f'{source}: {exc}') from None
    return MapData(tuple(out), scenario, source)


def load_map(path: Union[str, Path], crs: str = '', frame: Optional[LocalFrame] = None,
             grid: Any = None) -> MapData:
    """
    Load and validate a GeoJSON map file (or a map_server YAML map, see below).

    :param path: the file
    :param crs: the CRS of a file without a ``crs`` member ('' : the map frame, metres)
    :param frame: the map frame a geographic map is projected into (None: about its centre)
    :param grid: for a map_server YAML: the ``GridOptions`` its cells become obstacles by
    :raises MapError: when the file is missing, not JSON, or has a bad feature.
    """
    p = Path(path)
    nav2 = _nav2_map(p, grid)
    if nav2 is not None:
        return nav2
    try:
        text = p.read_text(encoding='utf-8')
    except OSError as exc:
        raise MapError(f'cannot read map {str(p)!r}: {exc.strerror or exc}') from None
    except UnicodeDecodeError as exc:
        raise MapError(f'{p}: not UTF-8 text (byte {exc.start}); a GeoJSON map is JSON text'
                       ) from None
    try:
        obj = json.loads(text, parse_constant=lambda c: float(c))
    except ValueError as exc:
        raise MapError(f'{p}: not valid JSON: {exc}') from None
    except RecursionError:
        raise MapError(f'{p}: JSON nested too deeply to read (a GeoJSON map needs a few '
                       'levels)') from None
    try:
        ref = geo_maps.georef(obj, crs, frame, str(p))  # a geographic map: projected
        if ref is None:
            return parse_map(obj, str(p))
        return replace(parse_map(geo_maps.project_document(obj, ref), str(p)), geo=ref)
    except RecursionError:
        raise MapError(f'{p}: a member is nested too deeply to be a GeoJSON map') from None


def maps_dir() -> Path:
    """Return ``config/maps`` of the source tree, else of the installed package share."""
    src = Path(__file__).resolve().parents[2] / 'config' / 'maps'
    if src.is_dir():
        return src
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('chase_planner')) / 'config' / 'maps'
    except (ImportError, LookupError, ValueError):
        return src


def find_map(name: Union[str, Path]) -> Path:
    """
    Return a map file: ``name`` itself if it is a file, else a map of :func:`maps_dir`.

    :param name: a path, or a map name in ``config/maps`` (``.geojson``, ``.yaml`` optional).
    :raises MapError: naming the maps there when there is no such file.
    """
    p = Path(name)
    if p.is_file():
        return p
    here = maps_dir()
    for cand in (here / p, here / f'{p}.geojson') + _nav2_names(here, p):
        if cand.is_file():
            return cand
    known = ', '.join(sorted({q.stem for q in here.glob('*.geojson')} | _nav2_known(here)))
    raise MapError(f'{name}: no such file, and not a scenario of config/maps ({known})')


# --- map_server YAML maps (chase_planner.io.nav2_map) --------------------------------------------

def scenario_of(obj: Any) -> Optional[Scenario]:
    """Return the scenario of a parsed ``scenario`` member (None: none), as GeoJSON maps have."""
    try:
        return _scenario(obj)
    except (KeyError, TypeError) as exc:
        raise MapError(f'bad scenario member: {exc}') from None


def _nav2_map(p: Path, grid: Any) -> Optional[MapData]:
    """Return the map of a map_server YAML file (``.yaml`` / ``.yml``), None for other files."""
    from chase_planner.io import nav2_map
    if p.suffix.lower() not in nav2_map.SUFFIXES:
        return None
    meta, result = nav2_map.load_nav2_map(p, grid)
    feats = tuple(Feature(i, f'cells {i}', (poly,)) for i, poly in enumerate(result.polygons))
    try:
        scenario = scenario_of(meta.scenario)
    except MapError as exc:
        raise MapError(f'{p}: {exc}') from None
    return MapData(feats, scenario, str(p))


def _nav2_names(here: Path, p: Path) -> Tuple[Path, ...]:
    return (here / f'{p}.yaml', here / f'{p}.yml')


def _nav2_known(here: Path) -> set:
    return {q.stem for q in here.glob('*.yaml')} | {q.stem for q in here.glob('*.yml')}
