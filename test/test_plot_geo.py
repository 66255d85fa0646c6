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

"""The picture of a geographic chase: metres about the datum, the datum, a scale bar."""

import json
from pathlib import Path
import re

from chase_planner.cli import main
from chase_planner.io.maps import load_map
from chase_planner.io.trace import read_trace
from chase_planner.plotting import datum_text, plot_trace, scale_length
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar
import pytest

MAPS = Path(__file__).resolve().parent.parent / 'config' / 'maps'
HARBOR = MAPS / 'boston_harbor.geojson'


def _bars(fig):
    return [a for a in fig.axes[0].get_children() if isinstance(a, AnchoredSizeBar)]


def _bar_label(bar) -> str:
    return next(c for c in bar.get_children()[0].get_children()
                if hasattr(c, 'get_text')).get_text()


@pytest.fixture(scope='module')
def harbor_trace(tmp_path_factory):
    t = tmp_path_factory.mktemp('geo') / 't.json'
    assert main(['sim', '--map', str(HARBOR), '--chaser=-70.948,42.318',
                 '--target=-70.945,42.316', '--target-motion', 'static', '--chaser-step', '20',
                 '--trace', str(t)]) == 0
    return t


def test_a_geographic_trace_has_a_scale_bar_and_the_datum_in_the_title(
        harbor_trace, tmp_path, capsys):
    trace = read_trace(harbor_trace)
    assert trace['datum'] == [42.32, -70.98]
    png = tmp_path / 'geo.png'
    fig = plot_trace(trace, load_map(HARBOR).polygons(), str(png))
    assert png.stat().st_size > 10_000
    ax = fig.axes[0]
    title = ax.get_title()
    assert '42.3200000\N{DEGREE SIGN} N' in title and '70.9800000\N{DEGREE SIGN} W' in title
    assert title.startswith(trace['method'])
    assert ax.get_xlabel() == 'x east of the datum (m)'
    assert ax.get_ylabel() == 'y north of the datum (m)'
    bars = _bars(fig)
    assert len(bars) == 1
    label = _bar_label(bars[0])
    assert re.fullmatch(r'[125]0* (m|km)', label), label
    # the bar is as long as it says, in data units (metres), and fits the view
    length = float(label.split()[0]) * (1000.0 if label.endswith('km') else 1.0)
    bar_width = bars[0].size_bar.get_children()[0].get_width()
    assert bar_width == pytest.approx(length)
    x0, x1 = ax.get_xlim()
    assert 0.1 * (x1 - x0) <= length <= 0.25 * (x1 - x0)
    # chase plot of the trace with its map draws the same
    capsys.readouterr()
    assert main(['plot', str(harbor_trace), '--map', str(HARBOR), '-o',
                 str(tmp_path / 'cli.png')]) == 0
    assert (tmp_path / 'cli.png').stat().st_size > 10_000
    # a given title keeps the datum
    fig = plot_trace(trace, [], str(tmp_path / 'titled.png'), title='harbour')
    assert fig.axes[0].get_title() == 'harbour\n' + datum_text(42.32, -70.98)


def test_a_metric_trace_has_neither(tmp_path, capsys):
    t = tmp_path / 'm.json'
    assert main(['sim', '--map', str(MAPS / 'single_obstacle.geojson'), '--trace', str(t)]) == 0
    assert json.loads(capsys.readouterr().out)['datum'] is None
    trace = read_trace(t)
    assert 'datum' not in trace
    fig = plot_trace(trace, [], str(tmp_path / 'm.png'))
    assert _bars(fig) == [] and '\N{DEGREE SIGN}' not in fig.axes[0].get_title()
    assert fig.axes[0].get_xlabel() == 'x (m)'


def test_a_bad_datum_in_a_trace_is_one_line(harbor_trace, tmp_path, capsys):
    trace = json.loads(harbor_trace.read_text())
    trace['datum'] = [95.0, 0.0]
    bad = tmp_path / 'bad.json'
    bad.write_text(json.dumps(trace))
    assert main(['plot', str(bad), '-o', str(tmp_path / 'bad.png')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'datum' in err[0]
    assert not (tmp_path / 'bad.png').exists()


@pytest.mark.parametrize('span, length', [(1.0, 0.2), (10.0, 2.0), (40.0, 10.0),
                                          (999.0, 200.0), (3000.0, 500.0), (4000.0, 1000.0),
                                          (25_000.0, 5000.0)])
def test_the_scale_length_is_round(span, length):
    assert scale_length(span) == pytest.approx(length)
    assert span / 10.0 <= scale_length(span) <= span / 4.0
    assert datum_text(-33.5, 151.25) == ('datum 33.5000000\N{DEGREE SIGN} S, '
                                         '151.2500000\N{DEGREE SIGN} E')
