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
``chase sim --live``: the Foxglove WebSocket server, checked with a client that is not ours.

The client is the ``websockets`` package speaking the Foxglove WebSocket protocol by hand:
the server's ``serverInfo`` and ``advertise`` (JSON), our ``subscribe``, and binary message
data (opcode 0x01, subscription id, timestamp, payload). The Foxglove SDK (like foxglove_bridge
3) names the protocol ``foxglove.sdk.v1``, the wire format of ``foxglove.websocket.v1``. Every
wait is bounded.
"""

import asyncio
import json
from pathlib import Path
import re
import select
import signal
import socket
import struct
import subprocess
import sys
import time
from typing import Dict, List, Tuple

from chase_planner.cli import main
from chase_planner.io import live
from mcap.reader import make_reader
import pytest
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

ROOT = Path(__file__).resolve().parent.parent
MAP = ROOT / 'config' / 'maps' / 'pendulum.geojson'
SUBPROTOCOL = 'foxglove.sdk.v1'


def start_chase(*flags: str, command: str = 'sim') -> Tuple[subprocess.Popen, int]:
    """Start ``chase sim --live`` on a free port; return the process and the port it serves."""
    proc = subprocess.Popen(
        [sys.executable, '-m', 'chase_planner.cli', command, '--live', '--live-port', '0',
         *flags], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True)
    deadline = time.monotonic() + 30.0
    line = ''
    while time.monotonic() < deadline:
        ready, _, _ = select.select([proc.stderr], [], [], 0.5)
        if ready:
            line = proc.stderr.readline()
            m = re.search(r'ws://127\.0\.0\.1:(\d+)', line)
            if m:
                return proc, int(m.group(1))
            if not line:
                break
    proc.kill()
    proc.wait(timeout=10)
    raise AssertionError(f'no address from chase sim --live: {line!r}')


async def watch(port: int, stop_after: int = 0, timeout: float = 60.0) -> Dict:
    """
    Connect, subscribe to every channel and collect until the server closes the connection.

    :param stop_after: return once this many status messages came (0: wait for the close)
    :return: advertised channels by id, and per channel the (timestamp, payload) received
    """
    got: Dict = {'channels': {}, 'data': {}, 'closed': False, 'info': None}
    async with connect(f'ws://127.0.0.1:{port}', subprotocols=[SUBPROTOCOL],
                       open_timeout=10, close_timeout=5) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        deadline = time.monotonic() + timeout
        subs: Dict[int, int] = {}
        try:
            while time.monotonic() < deadline:
                msg = await asyncio.wait_for(ws.recv(), deadline - time.monotonic())
                if isinstance(msg, str):
                    op = json.loads(msg)
                    if op['op'] == 'serverInfo':
                        got['info'] = op
                    elif op['op'] == 'advertise':
                        fresh = [c for c in op['channels'] if c['id'] not in got['channels']]
                        for c in fresh:
                            got['channels'][c['id']] = c
                            subs[len(subs) + 1] = c['id']
                        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                            {'id': sid, 'channelId': cid} for sid, cid in subs.items()
                            if cid in {c['id'] for c in fresh}]}))
                    continue
                assert msg[0] == 0x01, f'opcode {msg[0]}'
                sid, stamp = struct.unpack_from('<IQ', msg, 1)
                topic = got['channels'][subs[sid]]['topic']
                got['data'].setdefault(topic, []).append((stamp, bytes(msg[13:])))
                if stop_after and len(got['data'].get('/chase/status', [])) >= stop_after:
                    return got
        except ConnectionClosed:
            got['closed'] = True
    return got


def port_is_free(port: int) -> bool:
    """Return True when nothing listens on the port any more (TIME_WAIT aside) and it binds."""
    with socket.socket() as s:
        try:
            s.connect(('127.0.0.1', port))
            return False
        except ConnectionRefusedError:
            pass
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(('127.0.0.1', port))
            s.listen()
        except OSError:
            return False
    return True


def test_live_server_advertises_and_delivers_the_chase_in_order(tmp_path):
    mcap = tmp_path / 'live.mcap'
    proc, port = start_chase('--map', str(MAP), '--live-wait', '--live-speed', '10',
                             '--live-mcap', str(mcap))
    try:
        got = asyncio.run(watch(port))
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 0, err
    summary = json.loads(out.strip().splitlines()[-1])
    ticks = summary['ticks']
    assert summary['outcome'] == 'captured' and ticks > 10
    # the server closed the connection at the end of the run, and gave the port back
    assert got['closed'] and port_is_free(port)
    channels = {c['topic']: c for c in got['channels'].values()}
    assert set(channels) == set(live.CHANNELS)
    assert channels['/chase/markers']['schemaName'] == 'foxglove.SceneUpdate'
    assert channels['/chaser/cmd_pose']['schemaName'] == 'foxglove.PoseInFrame'
    assert channels['/chase/status']['encoding'] == 'json'
    data = got['data']
    # one message per tick (tick 0 included) on each tick channel, in order
    status = [json.loads(p) for _, p in data['/chase/status']]
    assert [s['tick'] for s in status] == list(range(ticks + 1))
    assert status[0]['data'] == 'IDLE' and status[-1]['data'] == summary['final_state']
    gaps = [json.loads(p) for _, p in data['/chase/distance']]
    assert [g['tick'] for g in gaps] == list(range(ticks + 1))
    assert abs(gaps[-1]['data'] - summary['final_gap']) < 1e-9
    for topic in ('/chase/markers', '/chaser/cmd_pose', '/target/pose', '/chaser/path'):
        assert len(data[topic]) == ticks + 1, topic
    for topic, msgs in data.items():
        stamps = [s for s, _ in msgs]
        assert stamps == sorted(stamps), topic
    assert len(data['/chase/obstacle_markers']) >= 1   # sent again to the new subscriber
    # the MCAP file holds the same channels and as many messages per tick
    with open(mcap, 'rb') as f:
        summary_rec = make_reader(f).get_summary()
    counts = {summary_rec.channels[i].topic: n
              for i, n in summary_rec.statistics.channel_message_counts.items()}
    assert set(counts) == set(live.CHANNELS)
    assert counts['/chase/status'] == counts['/chaser/cmd_pose'] == ticks + 1


def test_demo_live_serves_the_running_graph(tmp_path):
    bag = tmp_path / 'demo'
    proc, port = start_chase('--live-wait', '--speed-up', '4', '--quiet', '--output', str(bag),
                             command='demo')
    try:
        got = asyncio.run(watch(port, timeout=90))
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 0, err
    assert got['closed'] and port_is_free(port)
    assert out.strip().splitlines()[0].startswith('CAPTURED after ')
    status = [json.loads(p) for _, p in got['data']['/chase/status']]
    ticks = [s['tick'] for s in status]
    assert ticks == sorted(set(ticks)) and len(ticks) > 10
    assert status[-1]['data'] == 'CAPTURED'
    assert len(got['data']['/chase/obstacle_markers']) >= 1
    # the recorder keeps the viewers' topics too, so the layout shows the bag the same way
    meta = (bag / 'metadata.yaml').read_text()
    assert '/chase/obstacle_markers' in meta and '/chase/distance' in meta


def test_the_layout_shows_every_live_channel():
    layout = json.loads((ROOT / 'config' / 'foxglove_layout.json').read_text())
    named = set()
    for pid, cfg in layout['configById'].items():
        named |= set(cfg.get('topics', {}))
        named |= {p['value'].split('.')[0] for p in cfg.get('paths', [])}
        named |= {cfg[k] for k in ('topicPath', 'topicToRender') if k in cfg}
    assert set(live.CHANNELS) <= named


def test_ctrl_c_stops_the_server_cleanly():
    proc, port = start_chase('--max-ticks', '5000', '--target-motion', 'static',
                             '--target', '30,0', '--chaser-step', '0.01')
    try:
        got = asyncio.run(watch(port, stop_after=3, timeout=30))
        assert len(got['data']['/chase/status']) >= 3
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 130
    assert port_is_free(port)


def test_live_flags_refuse_bad_use(tmp_path, capsys):
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        taken = s.getsockname()[1]
        assert main(['sim', '--live', '--live-port', str(taken)]) == 2
    assert 'cannot serve on' in capsys.readouterr().err
    there = tmp_path / 'there.mcap'
    there.write_bytes(b'mine')
    assert main(['sim', '--live', '--live-port', '0', '--live-mcap', str(there)]) == 2
    assert 'cannot write MCAP file' in capsys.readouterr().err
    assert there.read_bytes() == b'mine'
    assert main(['sim', '--live-wait']) == 2
    assert main(['sim', '--live', '--live-speed', '0']) == 2
    out = capsys.readouterr()
    assert out.out == '' and 'need --live' in out.err


def test_play_paces_the_frames():
    now = [0.0]
    sent: List[float] = []

    class View:

        def show(self, frame):
            sent.append(now[0])

    def sleep(s):
        assert s > 0
        now[0] += s

    frames = [live.LiveFrame(k, (0.0, 0.0), None, 'IDLE', ((0.0, 0.0),)) for k in range(5)]
    assert live.play(View(), frames, rate=10.0, speed=2.0, clock=lambda: now[0],
                     sleep=sleep) == 5
    assert sent == pytest.approx([0.0, 0.05, 0.1, 0.15, 0.2])
