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
Nav2 map_server maps: a YAML file and its PGM / PNG image, read as nav2_map_server's map_io.

The YAML keys (docs/design.md section 12): ``image`` (relative to the YAML's folder unless
absolute), ``resolution`` (m/cell, > 0), ``origin`` ``[x, y, yaw]``, ``negate`` (0/1 or
true/false), ``occupied_thresh``, ``free_thresh`` and the optional ``mode`` (``trinary``,
the default, ``scale`` or ``raw``); every other key but ``scenario`` is ignored, as map_server
ignores it. ``scenario`` is this package's (the GeoJSON maps' member, section 5.4): chaser and
target starts and the target's bounds, which a map_server YAML has no place for.

Each pixel becomes a cell value as map_io's ``loadMapFromFile`` computes it:

- ``shade`` = the mean of the pixel's red, green and blue (a grey pixel: its grey) on 0..1;
  in trinary mode an image with an alpha channel adds the alpha (opaque = 1) to the mean;
- ``occ`` = ``shade`` when ``negate``, else ``1 - shade``;
- trinary: ``occ > occupied_thresh`` gives 100, ``occ < free_thresh`` 0, anything else -1
  (both comparisons strict, as the code has them);
- scale: a pixel that is not fully opaque is -1, else as trinary, but a value between the
  thresholds is ``rint((occ - free) / (occupied - free) * 100)``;
- raw: ``round(shade * 255)`` when it is in 0..100, else -1 (``negate`` is not used);
- image row 0 is the top of the map, so it becomes the last grid row (grid row 0 = bottom).

The grid then becomes polygons by :func:`chase_planner.core.grid.grid_polygons`;
``chase_planner.io.maps.load_map`` makes a ``MapData`` of them, one feature per polygon.
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any, Mapping, Optional, Tuple, Union

from chase_planner.core.grid import Grid, grid_polygons, GridError, GridPolygons
from chase_planner.core.params import GridOptions
from chase_planner.errors import MapError
import numpy as np

__all__ = ['MODES', 'Nav2Map', 'grid_of_image', 'load_nav2_map', 'read_map_yaml']

#: the values of ``mode``
MODES = ('trinary', 'scale', 'raw')
#: the file name endings of map_server YAML files
SUFFIXES = ('.yaml', '.yml')


@dataclass(frozen=True)
class Nav2Map:
    """
    The keys of a map_server YAML file, checked.

    :param image: the image file, resolved against the YAML's folder
    :param resolution: m per cell
    :param origin: ``(x, y, yaw)`` of the lower-left corner of the map
    :param negate: white is occupied
    :param occupied_thresh: occupancy above this is occupied
    :param free_thresh: occupancy below this is free
    :param mode: one of :data:`MODES`
    :param scenario: the optional ``scenario`` member, as parsed YAML
    """

    image: Path
    resolution: float
    origin: Tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str = 'trinary'
    scenario: Any = None


def _number(doc: Mapping[str, Any], key: str, source: str) -> float:
    if key not in doc:
        raise MapError(f'{source}: missing key {key!r} (a map_server YAML needs image, '
                       'resolution, origin, negate, occupied_thresh and free_thresh)')
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise MapError(f'{source}: {key} must be a finite number, got {v!r}')
    return float(v)


def read_map_yaml(path: Union[str, Path]) -> Nav2Map:
    """
    Read and check a map_server YAML file (the image is not opened).

    :param path: the YAML file
    :raises MapError: unreadable, not YAML, a key missing or of the wrong kind (one line)
    """
    from ruamel.yaml import YAML, YAMLError
    p = Path(path)
    try:
        text = p.read_text(encoding='utf-8')
    except OSError as exc:
        raise MapError(f'cannot read map {str(p)!r}: {exc.strerror or exc}') from None
    except UnicodeDecodeError as exc:
        raise MapError(f'{p}: not UTF-8 text (byte {exc.start}); a map_server map is YAML'
                       ) from None
    try:
        doc = YAML(typ='safe', pure=True).load(text)
    except (YAMLError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise MapError(f'{p}: not valid YAML: {first}') from None
    if not isinstance(doc, Mapping):
        raise MapError(f'{p}: a map_server YAML must be a mapping of keys')
    image = doc.get('image')
    if not isinstance(image, str) or not image:
        raise MapError(f"{p}: missing key 'image' (or it is empty): the image file name")
    resolution = _number(doc, 'resolution', str(p))
    if resolution <= 0.0:
        raise MapError(f'{p}: resolution {resolution:g} must be > 0 m per cell')
    origin = doc.get('origin')
    if 'origin' not in doc:
        _number(doc, 'origin', str(p))
    if (not isinstance(origin, list) or len(origin) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in origin)):
        raise MapError(f'{p}: origin must be [x, y, yaw], three finite numbers, got {origin!r}')
    if 'negate' not in doc:
        raise MapError(f"{p}: missing key 'negate' (0 or 1)")
    negate = doc['negate']
    if not isinstance(negate, (bool, int)):
        raise MapError(f'{p}: negate must be 0, 1, true or false, got {negate!r}')
    occ = _number(doc, 'occupied_thresh', str(p))
    free = _number(doc, 'free_thresh', str(p))
    for key, v in (('occupied_thresh', occ), ('free_thresh', free)):
        if not 0.0 <= v <= 1.0:
            raise MapError(f'{p}: {key} {v:g} must be in [0, 1]')
    mode = doc.get('mode', 'trinary')
    if mode not in MODES:
        raise MapError(f'{p}: mode {mode!r} must be one of {", ".join(MODES)}')
    img = Path(image)
    if not img.is_absolute():
        img = p.parent / img
    return Nav2Map(img, resolution, (float(origin[0]), float(origin[1]), float(origin[2])),
                   bool(negate), occ, free, mode, doc.get('scenario'))


def _channels(path: Path) -> Tuple[Any, Optional[Any], float]:
    """Return the image's RGB (h, w, 3) and alpha (h, w) or None as floats, and the maximum."""
    from PIL import Image, UnidentifiedImageError
    try:
        with Image.open(path) as im:
            im.load()
            mode = im.mode
            has_alpha = 'A' in im.getbands() or 'transparency' in im.info
            if mode in ('I;16', 'I;16B', 'I;16L', 'I'):
                grey = np.asarray(im, dtype=np.float64)
                top = 65535.0
                return np.repeat(grey[:, :, None], 3, axis=2), None, top
            rgba = np.asarray(im.convert('RGBA'), dtype=np.float64)
    except FileNotFoundError:
        raise MapError(f'image {str(path)!r} does not exist') from None
    except OSError as exc:
        kind = 'does not decode as an image' if isinstance(exc, UnidentifiedImageError) \
            else f'cannot be read: {exc}'
        raise MapError(f'image {str(path)!r} {kind}') from None
    except (ValueError, SyntaxError) as exc:     # Pillow's errors for truncated headers
        raise MapError(f'image {str(path)!r} does not decode: {exc}') from None
    return rgba[:, :, :3], (rgba[:, :, 3] if has_alpha else None), 255.0


def grid_of_image(meta: Nav2Map) -> Grid:
    """
    Return the occupancy grid of a map_server map, cell by cell as map_io computes it.

    :param meta: the checked YAML keys
    :raises MapError: the image does not exist or does not decode
    """
    rgb, alpha, top = _channels(meta.image)
    if meta.mode == 'trinary' and alpha is not None:
        total, n = rgb.sum(axis=2) + alpha, 4.0
    else:
        total, n = rgb.sum(axis=2), 3.0
    # map_io: the mean of the channels' quanta, scaled to 0..1 (8-bit quanta are 257 x v in
    # a 16-bit Magick build: the same arithmetic)
    scale = 65535.0 / top
    shade = (total * scale / n) / 65535.0
    occ = shade if meta.negate else 1.0 - shade
    out = np.full(shade.shape, -1, dtype=np.int8)
    if meta.mode == 'raw':
        value = np.floor(shade * 255.0 + 0.5)
        ok = (value >= 0) & (value <= 100)
        out[ok] = value[ok].astype(np.int8)
    else:
        occupied = meta.occupied_thresh < occ
        free = occ < meta.free_thresh
        out[occupied] = 100
        out[free & ~occupied] = 0
        if meta.mode == 'scale':
            between = ~occupied & ~free
            span = meta.occupied_thresh - meta.free_thresh
            if span > 0:
                out[between] = np.rint((occ[between] - meta.free_thresh) / span * 100.0
                                       ).astype(np.int8)
            if alpha is not None:
                out[alpha < top] = -1
    # image row 0 is the top of the map: grid row 0 is the image's last row
    return Grid(np.ascontiguousarray(out[::-1]), meta.resolution, meta.origin)


def load_nav2_map(path: Union[str, Path],
                  options: Optional[GridOptions] = None) -> Tuple[Nav2Map, GridPolygons]:
    """
    Load a map_server map: its checked keys and its obstacle polygons.

    ``chase_planner.io.maps.load_map`` makes the ``MapData`` of them (one feature per polygon).

    :param path: the YAML file
    :param options: how cells become obstacles (default: the specs' defaults)
    :raises MapError: a bad YAML key, a missing or undecodable image, a rejected polygon
    """
    meta = read_map_yaml(path)
    return meta, convert(grid_of_image(meta), options, str(path))


def convert(grid: Grid, options: Optional[GridOptions], name: str) -> GridPolygons:
    """
    Return the polygons of a grid with the obstacle_map options.

    :raises MapError: the obstacle pipeline rejected a polygon
    """
    o = options or GridOptions()
    try:
        return grid_polygons(grid, o.grid_threshold, o.grid_unknown_is_obstacle,
                             o.grid_simplify_tolerance, name)
    except GridError as exc:
        raise MapError(f'{name}: {exc}') from None
