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
Figures of a chase in the style of the paper's Figs. 6-8 (matplotlib, Agg, no display).

Obstacles filled grey, the target's trail yellow, the chaser's trail sea-green, the ticks spent
avoiding an obstacle (detours) highlighted, the capture or unreachable point marked, and a
legend naming the method and the tick count. A geographic chase (a trace with a ``datum``,
docs/design.md section 11) is drawn in metres east and north of the datum, with the datum's
latitude and longitude in the title and a scale bar of a round length.
"""

import logging
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.core.status import Outcome, Status
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar
import numpy as np

__all__ = ['datum_text', 'is_fleet', 'plot_bag', 'plot_fleet', 'plot_trace', 'scale_length']

logger = logging.getLogger(__name__)

#: default figure size in pixels (width, height)
DEFAULT_SIZE = (800, 600)
DPI = 100
TARGET_COLOR = 'gold'
CHASER_COLOR = 'seagreen'
DETOUR_COLOR = 'darkorange'
OBSTACLE_COLOR = '0.6'


def _ring_path(coords: Sequence[Tuple[float, float]]) -> Tuple[np.ndarray, List[int]]:
    pts = np.asarray(coords, dtype=float)[:, :2]
    codes = [MplPath.MOVETO] + [MplPath.LINETO] * (len(pts) - 2) + [MplPath.CLOSEPOLY]
    return pts, codes


def _polygon_patch(poly: Any) -> PathPatch:
    """Return a patch of a shapely polygon, holes included."""
    verts, codes = _ring_path(poly.exterior.coords)
    all_v, all_c = [verts], list(codes)
    for hole in poly.interiors:
        v, c = _ring_path(hole.coords)
        all_v.append(v)
        all_c.extend(c)
    path = MplPath(np.concatenate(all_v), all_c)
    return PathPatch(path, facecolor=OBSTACLE_COLOR, edgecolor='0.35', linewidth=0.8,
                     zorder=1)


def _merged(obstacles: List[Any]) -> List[Any]:
    """Return the union of the obstacles as polygons (pieces of one obstacle drawn as one)."""
    if not obstacles:
        return []
    from shapely.ops import unary_union
    union = unary_union(list(obstacles))
    return [g for g in getattr(union, 'geoms', [union]) if g.geom_type == 'Polygon']


def _detour_runs(ticks: Sequence[Dict[str, Any]]) -> List[List[List[float]]]:
    """Return the polylines travelled in consecutive AVOIDING ticks."""
    runs: List[List[List[float]]] = []
    current: List[List[float]] = []
    for t in ticks:
        if t.get('state') == Status.AVOIDING and t.get('moved'):
            pts = [list(p) for p in t['moved']]
            current.extend(pts if not current else pts[1:])
        elif current:
            runs.append(current)
            current = []
    if current:
        runs.append(current)
    return [r for r in runs if len(r) > 1]


def _chaser_polyline(ticks: Sequence[Dict[str, Any]]) -> np.ndarray:
    pts: List[List[float]] = [list(ticks[0]['chaser'])]
    for t in ticks[1:]:
        moved = t.get('moved') or [t['chaser']]
        pts.extend(list(p) for p in moved[1:] if p)
        if not moved[1:]:
            pts.append(list(t['chaser']))
    return np.asarray(pts, dtype=float)


def scale_length(span: float) -> float:
    """
    Return the round length (1, 2 or 5 times a power of ten, metres) of a scale bar.

    The largest such length not above a quarter of ``span``, the width of the view.

    :param span: the width of the view, metres (> 0)
    """
    if not (math.isfinite(span) and span > 0.0):
        return 1.0
    quarter = span / 4.0
    power = 10.0 ** math.floor(math.log10(quarter))
    return max(m * power for m in (1.0, 2.0, 5.0) if m * power <= quarter * (1.0 + 1e-9))


def _length_text(length: float) -> str:
    return f'{length / 1000.0:g} km' if length >= 1000.0 else f'{length:g} m'


def datum_text(latitude: float, longitude: float) -> str:
    """Return e.g. ``datum 42.3200000 N, 70.9800000 W`` (degrees, 7 decimals: ~1 cm)."""
    return (f'datum {abs(latitude):.7f}\N{DEGREE SIGN} {"S" if latitude < 0 else "N"}, '
            f'{abs(longitude):.7f}\N{DEGREE SIGN} {"W" if longitude < 0 else "E"}')


def _geographic(ax: Any) -> None:
    """Label the axes in metres about the datum and add a scale bar."""
    ax.set_xlabel('x east of the datum (m)')
    ax.set_ylabel('y north of the datum (m)')
    ax.apply_aspect()                 # the limits as drawn (equal aspect)
    x0, x1 = ax.get_xlim()
    length = scale_length(x1 - x0)
    bar = AnchoredSizeBar(ax.transData, length, _length_text(length), 'lower right',
                          pad=0.5, borderpad=0.5, sep=4, frameon=True, size_vertical=0.0,
                          fontproperties={'size': 'small'})
    bar.patch.set_alpha(0.8)
    ax.add_artist(bar)


#: heading arrows drawn along a body's trail (docs/design.md section 18)
HEADING_ARROWS = 20


def heading_arrows(trace: Dict[str, Any]) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """
    Return where and which way to draw the body's heading: (points, unit vectors), or None.

    Only a trace of a body that turns (``kinematics`` diff_drive or ackermann) whose ticks
    record ``heading`` has them: at most :data:`HEADING_ARROWS` ticks evenly spread over the
    run, the first and the last included.
    """
    ticks = trace.get('ticks') or []
    if trace.get('kinematics', 'holonomic') == 'holonomic':
        return None
    rows = [t for t in ticks if 'heading' in t]
    if not rows:
        return None
    idx = np.unique(np.linspace(0, len(rows) - 1, min(HEADING_ARROWS, len(rows))).round()
                    .astype(int))
    xy = np.asarray([rows[i]['chaser'] for i in idx], dtype=float)
    yaw = np.asarray([rows[i]['heading'] for i in idx], dtype=float)
    return xy, np.column_stack([np.cos(yaw), np.sin(yaw)])


def plot_trace(trace: Dict[str, Any], obstacles: List[Any], path: str,
               title: Optional[str] = None,
               size: Tuple[int, int] = DEFAULT_SIZE) -> Figure:
    """
    Draw a chase, write it as a PNG and return the figure.

    A trace with a ``datum`` ([latitude, longitude]) is geographic: its title ends with the
    datum, the axes are metres east and north of it and a scale bar shows a round length.

    :param trace: a trace with the fixed keys of docs/design.md section 5.6
    :param obstacles: shapely Polygons to draw (holes allowed)
    :param path: the PNG file to write
    :param title: figure title (default: method and outcome)
    :param size: width and height in pixels
    """
    ticks = trace['ticks']
    if not ticks:
        raise ValueError('the trace has no ticks')
    if is_fleet(trace):
        plot_fleet(trace, obstacles, path, title, size)
        return
    fig = Figure(figsize=(size[0] / DPI, size[1] / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for poly in _merged(obstacles):
        ax.add_patch(_polygon_patch(poly))
    if obstacles:
        ax.plot([], [], 's', color=OBSTACLE_COLOR, markersize=9, label='obstacles')

    target = np.asarray([t['target'] for t in ticks], dtype=float)
    chaser = _chaser_polyline(ticks)
    ax.plot(target[:, 0], target[:, 1], '-', color=TARGET_COLOR, linewidth=2.0,
            label='target', zorder=3)
    ax.plot(chaser[:, 0], chaser[:, 1], '-', color=CHASER_COLOR, linewidth=2.0,
            label='chaser', zorder=4)
    for i, run in enumerate(_detour_runs(ticks)):
        d = np.asarray(run, dtype=float)
        ax.plot(d[:, 0], d[:, 1], '-', color=DETOUR_COLOR, linewidth=3.5, alpha=0.8,
                label='detour' if i == 0 else None, zorder=5)
    ax.plot(*chaser[0], 'o', color=CHASER_COLOR, markeredgecolor='k', zorder=6,
            label='chaser start')
    ax.plot(*target[0], 'o', color=TARGET_COLOR, markeredgecolor='k', zorder=6,
            label='target start')
    end = chaser[-1]
    outcome = trace.get('outcome', Outcome.TIMEOUT)
    if outcome == Outcome.CAPTURED:
        ax.plot(*end, '*', color='crimson', markersize=16, markeredgecolor='k', zorder=7,
                label='capture')
    elif outcome == Outcome.UNREACHABLE:
        ax.plot(*end, 'X', color='crimson', markersize=13, markeredgecolor='k', zorder=7,
                label='unreachable')
        ax.plot(*target[-1], 'x', color='k', markersize=10, zorder=7)

    arrows = heading_arrows(trace)
    if arrows is not None:
        xy, uv = arrows
        size = 0.04 * max(float(np.ptp(chaser, axis=0).max()), 1.0)   # of the trail's extent
        ax.quiver(xy[:, 0], xy[:, 1], size * uv[:, 0], size * uv[:, 1], color='k',
                  angles='xy', scale_units='xy', scale=1.0, width=0.004, zorder=8,
                  label=f"heading ({trace.get('kinematics')})")
    n = len(ticks) - 1
    method = trace.get('method') or 'unknown'
    ax.legend(title=f'{method}: {n} ticks, {outcome}', loc='best', fontsize='small',
              framealpha=0.85)
    text = title if title is not None else f'{method} ({outcome})'
    datum = trace.get('datum')
    if datum is not None:
        text = f'{text}\n{datum_text(float(datum[0]), float(datum[1]))}'
    ax.set_title(text)
    ax.set_aspect('equal', adjustable='datalim')
    ax.autoscale_view()
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.grid(True, linewidth=0.3, alpha=0.5)
    fig.tight_layout()
    if datum is not None:
        _geographic(ax)
    fig.savefig(path, format='png', dpi=DPI)
    logger.info('wrote %s', path)
    return fig


def is_fleet(trace: Dict[str, Any]) -> bool:
    """Return True for a trace of more than one chaser or target (docs/design.md sec. 14)."""
    first = trace['ticks'][0] if trace.get('ticks') else {}
    return len(first.get('chasers') or ()) > 1 or len(first.get('targets') or ()) > 1


#: the colours of targets 0, 1, ... (cycled); a chaser is drawn in its target's colour
FLEET_COLORS = ('tab:blue', 'tab:orange', 'tab:green', 'tab:red', 'tab:purple', 'tab:brown',
                'tab:pink', 'tab:olive', 'tab:cyan')
#: the colour of a chaser while it holds without a target
HOLD_COLOR = '0.45'


def _fleet_color(j: Optional[int]) -> str:
    return HOLD_COLOR if j is None else FLEET_COLORS[j % len(FLEET_COLORS)]


def plot_fleet(trace: Dict[str, Any], obstacles: List[Any], path: str,
               title: Optional[str] = None, size: Tuple[int, int] = DEFAULT_SIZE) -> None:
    """
    Draw a fleet chase: each target in its own colour, each chaser's trail in its target's.

    A target's trail is a thick line with a circle at its start and a star where it was
    captured; a chaser's trail is thinner, each tick coloured by the target it chased on that
    tick (grey while it held), with a square at its start and its index at its end.

    :param trace: a trace with ``chasers``, ``targets`` and ``assignment`` in every tick
    :param obstacles: shapely Polygons to draw
    :param path: the PNG file to write
    :param title: figure title (default: method and outcome)
    :param size: width and height in pixels
    """
    from matplotlib.collections import LineCollection

    ticks = trace['ticks']
    fig = Figure(figsize=(size[0] / DPI, size[1] / DPI), dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for poly in _merged(obstacles):
        ax.add_patch(_polygon_patch(poly))
    k, m = len(ticks[0]['chasers']), len(ticks[0]['targets'])
    for j in range(m):
        pts = np.asarray([t['targets'][j] for t in ticks], dtype=float)
        color = _fleet_color(j)
        ax.plot(pts[:, 0], pts[:, 1], '-', color=color, linewidth=3.0, alpha=0.55, zorder=3,
                label=f'target {j}')
        ax.plot(*pts[0], 'o', color=color, markeredgecolor='k', zorder=6)
    captured = trace.get('captured') or []
    for j, done in enumerate(captured):
        if done:
            ax.plot(*ticks[-1]['targets'][j], '*', color=_fleet_color(j), markersize=15,
                    markeredgecolor='k', zorder=7)
    for i in range(k):
        segs, colors = [], []
        for a, b in zip(ticks, ticks[1:]):
            moves = b.get('moves')
            line = moves[i] if moves else [a['chasers'][i], b['chasers'][i]]
            if len(line) > 1:
                segs.append(np.asarray(line, dtype=float))
                colors.append(_fleet_color(b['assignment'][i]))
        if segs:
            ax.add_collection(LineCollection(segs, colors=colors, linewidths=1.6, zorder=4))
        start, end = ticks[0]['chasers'][i], ticks[-1]['chasers'][i]
        ax.plot(*start, 's', color=_fleet_color(ticks[-1]['assignment'][i]),
                markeredgecolor='k', markersize=6, zorder=6)
        ax.annotate(str(i), end, fontsize=7, zorder=8)
    ax.plot([], [], 's', color='w', markeredgecolor='k', label='chaser start')
    outcome = trace.get('outcome', Outcome.TIMEOUT)
    method = trace.get('method') or 'unknown'
    n = len(ticks) - 1
    ax.legend(title=f'{method}: {k} chasers, {m} targets, {n} ticks, {outcome}', loc='best',
              fontsize='small', framealpha=0.85)
    ax.set_title(title if title is not None else f'{method} fleet ({outcome})')
    ax.set_aspect('equal', adjustable='datalim')
    ax.autoscale_view()
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.grid(True, linewidth=0.3, alpha=0.5)
    fig.tight_layout()
    fig.savefig(path, format='png', dpi=DPI)
    logger.info('wrote %s', path)


def plot_bag(bag: str, path: str, title: Optional[str] = None,
             size: Tuple[int, int] = DEFAULT_SIZE) -> Dict[str, Any]:
    """
    Draw a recorded chase (a bag) and return the trace it was drawn from.

    :param bag: the bag directory
    :param path: the PNG file to write
    :param title: figure title
    :param size: width and height in pixels
    """
    from chase_planner.io.run import load_run, obstacle_polygons, trace_from_run

    run = load_run(bag)
    trace = trace_from_run(run)
    plot_trace(trace, obstacle_polygons(run), path, title, size)
    return trace
