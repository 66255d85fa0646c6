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

"""Recorded tracks as targets (docs/design.md section 19): readers, replay, emulator, chase sim."""

import csv
from datetime import datetime, timezone
import json
import math
from pathlib import Path

from chase_planner import cli
from chase_planner.core.geo import LocalFrame
from chase_planner.core.params import ParamError
from chase_planner.core.track import fixes_inside, Track, TrackMotion
from chase_planner.core.world import World
from chase_planner.io.bag import BagWriter
from chase_planner.io.tracks import load_track, TrackError
from chase_planner.ros.target_emulator_node import TargetEmulatorNode
from geometry_msgs.msg import PoseStamped
import gpxpy
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from ros_helpers import Collector, overrides, spin_until
from sensor_msgs.msg import NavSatFix, NavSatStatus
from shapely.geometry import box

ROOT = Path(__file__).resolve().parent.parent
TRACKS = ROOT / 'config' / 'tracks'
FERRY = TRACKS / 'staten_island_ferry.csv'
WALK = TRACKS / 'cerknica_walk.gpx'
BIRD = TRACKS / 'oystercatcher_assen.csv'
FRAME = LocalFrame(40.67, -74.04)


def _utc(text):
    t = datetime.fromisoformat(text)
    return t.replace(tzinfo=timezone.utc).timestamp()


def _head(path, n=6):
    """Return the first ``n`` rows of a shipped CSV track, and their (time, lon, lat)."""
    rows = list(csv.DictReader(open(path, encoding='utf-8')))[:n]
    if 'BaseDateTime' in rows[0]:
        return rows, [(_utc(r['BaseDateTime']), float(r['LON']), float(r['LAT'])) for r in rows]
    return rows, [(_utc(r['timestamp']), float(r['location-long']), float(r['location-lat']))
                  for r in rows]


def _csv_sample(tmp_path, path, n=6):
    lines = open(path, encoding='utf-8').read().splitlines(keepends=True)[:n + 1]
    out = tmp_path / path.name
    out.write_text(''.join(lines), encoding='utf-8')
    return out, _head(path, n)[1]


def _gpx_sample(tmp_path, n=6):
    doc = gpxpy.parse(WALK.read_text(encoding='utf-8'))
    seg = doc.tracks[0].segments[0]
    seg.points = seg.points[:n]
    out = tmp_path / 'walk.gpx'
    out.write_text(doc.to_xml(), encoding='utf-8')
    return out, [(p.time.timestamp(), p.longitude, p.latitude) for p in seg.points]


def _geojson_sample(tmp_path, n=6):
    fixes = _head(FERRY, n)[1]
    doc = {'type': 'Feature', 'crs': {'type': 'name', 'properties': {
        'name': 'urn:ogc:def:crs:OGC:1.3:CRS84'}},
        'geometry': {'type': 'LineString', 'coordinates': [[lo, la] for _, lo, la in fixes]},
        'properties': {'times': [datetime.fromtimestamp(t, timezone.utc).isoformat()
                                 for t, _, _ in fixes]}}
    out = tmp_path / 'ferry.geojson'
    out.write_text(json.dumps(doc), encoding='utf-8')
    return out, fixes


def _bag_sample(tmp_path, n=6):
    _, fixes = _gpx_sample(tmp_path, n)
    w = BagWriter(tmp_path / 'bag')
    conn = w.add_topic('/target/fix', 'sensor_msgs/msg/NavSatFix')
    for k, (t, lon, lat) in enumerate(fixes):
        m = NavSatFix()
        m.header.stamp.sec, m.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
        m.latitude, m.longitude = lat, lon
        m.status.status = NavSatStatus.STATUS_FIX
        w.write(conn, int(t * 1e9) + 5, serialize_message(m))
        if k == 2:                    # a fix the planner would drop is left out, and counted
            m.status.status = NavSatStatus.STATUS_NO_FIX
            w.write(conn, int(t * 1e9) + 6, serialize_message(m))
    w.close()
    return tmp_path / 'bag', fixes


SAMPLES = {'ais_csv': lambda p: _csv_sample(p, FERRY), 'movebank_csv': lambda p: _csv_sample(
    p, BIRD), 'gpx': _gpx_sample, 'geojson': _geojson_sample, 'bag_fix': _bag_sample}


@pytest.mark.parametrize('kind', sorted(SAMPLES))
def test_each_format_reads_a_real_sample_to_the_same_positions_and_times(tmp_path, kind):
    path, fixes = SAMPLES[kind](tmp_path)
    rec = load_track(path)
    assert rec.geographic and len(rec) == len(fixes)
    assert rec.skipped == (1 if kind == 'bag_fix' else 0)
    frame = LocalFrame(fixes[0][2], fixes[0][1])
    track = rec.in_frame(frame)
    t0 = fixes[0][0]
    assert rec.epoch == pytest.approx(t0, abs=1e-3)
    for k, (t, lon, lat) in enumerate(fixes):
        assert track.times[k] == pytest.approx(t - t0, abs=1e-3)        # 1 ms
        x, y = frame.point(lon, lat)
        assert math.hypot(track.xy[k, 0] - x, track.xy[k, 1] - y) <= 1e-3   # 1 mm


def test_a_metric_csv_and_a_pose_bag_are_taken_as_they_are(tmp_path):
    p = tmp_path / 'm.csv'
    p.write_text('t,x,y\n0.0,1.0,2.0\n0.5,3.0,2.0\n', encoding='utf-8')
    track = load_track(p).in_frame(FRAME)
    assert track.xy.tolist() == [[1.0, 2.0], [3.0, 2.0]] and track.times.tolist() == [0.0, 0.5]
    w = BagWriter(tmp_path / 'poses')
    conn = w.add_topic('/target/pose', 'geometry_msgs/msg/PoseStamped')
    for k in range(3):
        m = PoseStamped()
        m.header.stamp.sec = 100 + k
        m.pose.position.x, m.pose.position.y = float(k), -1.0
        w.write(conn, (100 + k) * 10 ** 9, serialize_message(m))
    w.close()
    rec = load_track(tmp_path / 'poses')
    assert not rec.geographic
    assert rec.in_frame(None).xy.tolist() == [[0.0, -1.0], [1.0, -1.0], [2.0, -1.0]]


BAD = {
    'no time column': ('t.csv', 'lat,lon\n1,2\n1,3\n', r'no time column.*timestamp/'
                       r'basedatetime.*the header has lat, lon'),
    'no position column': ('t.csv', 'time,a\n1,2\n', r'no position column.*location-lat'),
    'empty file': ('t.csv', '', 'empty file'),
    'header only': ('t.csv', 'time,lat,lon\n', 'empty track'),
    'times out of order': ('t.csv', 'time,lat,lon\n2020-01-01T00:00:05,1,2\n'
                           '2020-01-01T00:00:01,1,2.001\n', r'times must increase.*fix 1'),
    'a repeated time': ('t.csv', 'time,lat,lon\n1,1,2\n1,1,2.001\n', 'times must increase'),
    'NaN': ('t.csv', 'time,lat,lon\n0,1,2\n1,nan,2\n', r"line 3, column lat: 'nan' is not a "
            'finite number'),
    'not a time': ('t.csv', 'time,lat,lon\n0,1,2\nnoon,1,2\n', r"time 1: 'noon' is no time"),
    'not an ISO time': ('t.csv', 'time,lat,lon\n2020-01-01T00:00:00,1,2\nnoon,1,2\n',
                        r"time 1: 'noon' is no time \(ISO 8601"),
    'latitude out of range': ('t.csv', 'time,lat,lon\n0,1,2\n1,95,2\n',
                              r'fix 1 is no longitude/latitude'),
    'two vessels': ('t.csv', 'MMSI,BaseDateTime,LAT,LON\n1,2020-01-01T00:00:00,1,2\n'
                    '2,2020-01-01T00:00:01,1,2\n', r'holds 2 tracks \(column MMSI'),
    'one fix': ('t.csv', 'time,lat,lon\n0,1,2\n', 'at least 2 fixes'),
    'a wrong CRS': ('t.geojson', json.dumps({
        'type': 'Feature', 'crs': {'type': 'name', 'properties': {'name': 'EPSG:99999'}},
        'geometry': {'type': 'LineString', 'coordinates': [[0, 0], [1, 1]]},
        'properties': {'times': [0, 1]}}), "'EPSG:99999' is not a CRS"),
    'no times member': ('t.geojson', json.dumps({
        'type': 'LineString', 'coordinates': [[0, 0], [1, 1]]}), 'no times member'),
    'a gpx point without time': ('t.gpx', '<gpx version="1.1" creator="x"><trk><trkseg>'
                                 '<trkpt lat="1" lon="2"/></trkseg></trk></gpx>',
                                 'track point 0 has no <time>'),
    'an empty gpx': ('t.gpx', '<gpx version="1.1" creator="x"></gpx>', 'no track points'),
    'not gpx': ('t.gpx', 'hello', 'not a GPX file'),
    'unknown format': ('t.kml', '<kml/>', 'unknown track format .kml'),
}


@pytest.mark.parametrize('case', sorted(BAD))
def test_a_bad_track_file_is_one_line_naming_what_is_wrong(tmp_path, case):
    name, text, message = BAD[case]
    p = tmp_path / name
    p.write_text(text, encoding='utf-8')
    with pytest.raises(TrackError, match=message) as err:
        load_track(p).in_frame(None)
    assert '\n' not in str(err.value) and str(p) in str(err.value)


def test_chase_sim_refuses_a_bad_track_with_exit_2_and_one_line(tmp_path, capsys):
    p = tmp_path / 'bad.csv'
    p.write_text('a,b\n1,2\n', encoding='utf-8')
    assert cli.main(['sim', '--target-track', str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'no time column' in err and 'Traceback' not in err


SQUARE = Track(np.array([0.0, 10.0, 30.0]), np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 20.0]]))


def test_the_replay_is_exact_at_fixes_and_linear_between():
    assert SQUARE.position_at(0.0) == (0.0, 0.0)
    assert SQUARE.position_at(10.0) == (10.0, 0.0)
    assert SQUARE.position_at(30.0) == (10.0, 20.0)
    assert SQUARE.position_at(2.5) == pytest.approx((2.5, 0.0))
    assert SQUARE.position_at(20.0) == pytest.approx((10.0, 10.0))
    m = TrackMotion(SQUARE, 0.1)
    got = [m.step() for _ in range(300)]
    for k, p in enumerate(got, 1):        # step k is at 0.1 k s of track time
        assert p == pytest.approx(SQUARE.position_at(0.1 * k), abs=1e-9)
    assert got[99] == pytest.approx((10.0, 0.0), abs=1e-9)


def test_time_scale_start_offset_hold_and_loop():
    fast = TrackMotion(SQUARE, 0.1, time_scale=10.0, start_offset=5.0)
    assert fast.position == (5.0, 0.0)
    assert fast.step() == pytest.approx((6.0, 0.0))        # 0.1 s of 10x: one track second
    for _ in range(30):
        fast.step()
    assert fast.position == (10.0, 20.0) and fast.finished           # holds the last fix
    loop = TrackMotion(SQUARE, 1.0, time_scale=10.0, end='loop')
    assert [loop.step() for _ in range(4)] == [pytest.approx(p) for p in (
        (10.0, 0.0), (10.0, 10.0), (10.0, 20.0), (10.0, 0.0))]        # 40 s: 10 s into it again
    with pytest.raises(ValueError, match='time_scale'):
        TrackMotion(SQUARE, 0.1, time_scale=0.0)
    with pytest.raises(ValueError, match='end must be'):
        TrackMotion(SQUARE, 0.1, end='bounce')


def test_a_track_through_an_obstacle_is_replayed_there_and_counted():
    world = World([box(4.0, -1.0, 6.0, 1.0)])
    m = TrackMotion(SQUARE, 1.0, world=world)
    got = [m.step() for _ in range(10)]
    assert got[4] == pytest.approx((5.0, 0.0))              # inside the box: not re-routed
    assert m.inside_ticks == 1          # only x = 5 of the steps is inside (4 and 6 are on it)
    assert fixes_inside(SQUARE, world) == 0 and fixes_inside(SQUARE, World([box(9, -1, 11, 1)]))


def test_the_shipped_ferry_track_has_fixes_in_the_slip_at_whitehall():
    from chase_planner.io.maps import load_map
    md = load_map(str(ROOT / 'config' / 'maps' / 'new_york_harbor.geojson'))
    track = load_track(FERRY).in_frame(md.geo.frame)
    assert fixes_inside(track, World(md.polygons())) == 4


def test_the_emulator_publishes_a_track_in_time(context, executor):
    frame = load_track(WALK).centre_frame()
    node = TargetEmulatorNode(context=context, parameter_overrides=overrides(
        motion='track', track_file=str(WALK), track_time_scale=10.0, rate=50.0,
        output='both'))
    executor.add_node(node)
    assert node.frame == frame                         # the track's centre: no datum given
    poses = Collector(node, PoseStamped, 'target/pose')
    fixes = Collector(node, NavSatFix, 'target/fix')
    assert spin_until(executor, lambda: len(poses) >= 20 and len(fixes) >= 20, timeout=20.0)
    track = node.motion.track
    # tick k of 50 Hz at 10x is 0.2 k s of the track: the poses are the interpolation at
    # consecutive ticks (the first few may go out before the subscription is matched)
    pts = [(m.pose.position.x, m.pose.position.y) for m in poses.msgs[:20]]
    k0 = min(range(1, 200), key=lambda k: math.dist(pts[0], track.position_at(0.2 * k)))
    for i, p in enumerate(pts):
        assert math.dist(p, track.position_at(0.2 * (k0 + i))) <= 0.01
    f = fixes.msgs[0]
    assert min(math.dist(frame.point(f.longitude, f.latitude), track.position_at(0.2 * k))
               for k in range(1, 200)) <= 0.01


def test_the_emulator_refuses_a_bad_track_in_one_line(context, tmp_path):
    with pytest.raises(ParamError, match="'track_file'.*needs a track file"):
        TargetEmulatorNode(context=context, parameter_overrides=overrides(motion='track'))
    p = tmp_path / 'empty.gpx'
    p.write_text('<gpx version="1.1" creator="x"></gpx>', encoding='utf-8')
    with pytest.raises(ParamError, match='no track points'):
        TargetEmulatorNode(context=context, parameter_overrides=overrides(
            motion='track', track_file=str(p)))


@pytest.mark.parametrize('name, map_name, chaser, step, radius', [
    ('staten_island_ferry.csv', 'new_york_harbor', None, 9.0, 5.0),
    ('cerknica_walk.gpx', None, (150.0, 0.0), 2.5, 1.0),
    ('oystercatcher_assen.csv', None, (0.0, 300.0), 2.0, 5.0),
])
def test_a_chase_of_each_shipped_track_captures(name, map_name, chaser, step, radius):
    """At 1 Hz and about 1.5x (the bird: 2x) the track's moving speed, every chase captures."""
    from chase_planner.core.params import PlannerConfig
    from chase_planner.core.sim import run_sim
    from chase_planner.io.maps import find_map, load_map
    rec = load_track(TRACKS / name)
    polys, frame = [], None
    if map_name:
        md = load_map(find_map(map_name))
        polys, frame, chaser = md.polygons(), md.geo.frame, md.scenario.chaser
    track = rec.in_frame(frame)
    world = World(polys)
    m = TrackMotion(track, 1.0, world=world)
    config = PlannerConfig(chaser_step=step, tick_rate=1.0, capture_radius=radius)
    r = run_sim(world, config, chaser, m, 2000)
    assert r.outcome == 'captured', (name, r.outcome, r.ticks)
    gap = math.dist(r.trace['ticks'][-1]['chaser'], r.trace['ticks'][-1]['target'])
    assert gap <= radius


def test_chase_sim_replays_a_shipped_track_alone_and_in_a_fleet(capsys):
    argv = ['sim', '--map', str(ROOT / 'config' / 'maps' / 'new_york_harbor.geojson'),
            '--target-track', str(FERRY), '--tick-rate', '1', '--chaser-step', '9',
            '--capture-radius', '5', '--max-ticks', '1500', '--track-start-offset', '900']
    assert cli.main(argv) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out['captured'] == 1 and out['track']['fixes'] == 51
    assert out['track']['fixes_inside'] == 4 and out['track']['duration'] == 3564.0
    assert out['datum'] == pytest.approx([40.67, -74.04])      # the map's datum
    assert cli.main(['sim', '--target-track', str(WALK), '--targets', '2', '--chaser-step',
                     '3', '--tick-rate', '1', '--capture-radius', '1', '--chaser',
                     '50,0', '--max-ticks', '600']) == 0
    fleet = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert fleet['targets'] == 2 and fleet['captured'] == 2
    assert fleet['datum'] == pytest.approx([45.769031737, 14.358109483])   # the track's centre


def test_the_fleet_node_spreads_its_targets_along_one_track(context):
    from chase_planner.ros.fleet_node import FleetNode
    fleet = FleetNode(context=context, parameter_overrides=overrides(
        chasers=1, targets=2, motion='track', track_file=str(WALK), tick_rate=10.0,
        track_time_scale=5.0))
    try:
        track = load_track(WALK).in_frame(None)
        got = [m.position for m in fleet.motions]
        assert got[0] == pytest.approx(track.position_at(0.0), abs=1e-9)
        assert got[1] == pytest.approx(track.position_at(track.duration / 2), abs=1e-9)
    finally:
        fleet.destroy_node()
    with pytest.raises(ParamError, match="'track_file'"):
        FleetNode(context=context, parameter_overrides=overrides(motion='track'))
