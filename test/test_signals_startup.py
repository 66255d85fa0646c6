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
A signal at any stage of start-up stops every executable cleanly (docs/design.md section 16).

Each executable runs as its console script, as a user runs it, and is signalled during its
imports, at the end of its construction (its first log line) and while it spins, with SIGINT at
its default and inherited as ignored (a background job of a non-interactive shell): no hang, no
traceback, exit code 0, the recorder's bag readable, the planner's last command a hold.
"""

import ast
import copy
import os
from pathlib import Path
import signal
import subprocess
import sys

from chase_planner.bench.reliability.report import met
from chase_planner.bench.reliability.signals import ALL, goals, run_signal_cycles
from chase_planner.bench.reliability.signals import section, to_markdown
import pytest

ROOT = Path(__file__).resolve().parent.parent

#: the delay of each executable's cycles, in the order (SIGINT, default), (SIGINT, ignored),
#: (SIGTERM, default), (SIGTERM, ignored). 'importing': numpy is loaded, the node module's
#: imports are under way; 'logged': the end of the node's construction, its first log line;
#: 'spinning': a little later (the planner: once two of its commands have arrived). Every
#: executable meets the three stages, and every (signal, mode) meets each stage somewhere.
DELAYS = {
    'planner': ['spinning', 'importing', 'logged', 'spinning'],
    'target_emulator': ['importing', 'logged', 'spinning', 'importing'],
    'obstacle_map': ['logged', 'importing', 'importing', 'spinning'],
    'recorder': ['importing', 'spinning', 'logged', 'importing'],
    'fleet': ['importing', 'spinning', 'importing', 'logged'],
}


@pytest.mark.parametrize('name', ALL)
def test_signal_at_each_stage_of_start_up_stops_cleanly(name):
    r = run_signal_cycles(1, busy=0, executables=[name], delays=DELAYS[name])
    c = r['executables'][name]
    report = to_markdown(r)
    assert c['cycles'] == 4
    assert c['failures'] == [], report
    assert c['hangs'] == 0, report
    assert c['tracebacks'] == 0, report
    assert c['codes'] == {'0': 4}, report
    assert c['early']['cycles'] == 0, report      # every signal came after the first line
    if name == 'recorder':
        # a bag exists once the node was built, and it is readable
        assert c['bags']['unreadable'] == 0, report
        assert c['bags']['readable'] >= 2, report
    if name == 'planner':
        # signalled while chasing, its last command holds
        assert c['holds']['not_hold'] == 0, report
        assert c['holds']['hold'] >= 2, report
    assert set(DELAYS) == set(ALL)
    # the rows chase reliability --signals reports: met, and not met once a cycle failed
    rows = goals(r)
    assert rows and all(res.endswith(met(True)) for _, res in rows), rows
    assert section(r)[1] == '## Signals at any moment of start-up (item 1)'
    failed = copy.deepcopy(r)
    failed['executables'][name]['failures'].append('SIGINT, SIGINT default, delay 0.1 s: hang')
    assert goals(failed)[0][1].endswith(met(False))


def test_console_scripts_start_at_the_entry_module():
    """setup.py runs every node through ros/entry.py, which imports no heavy module."""
    tree = ast.parse((ROOT / 'setup.py').read_text(encoding='utf-8'))
    scripts = next(ast.literal_eval(k.value)['console_scripts'] for n in ast.walk(tree)
                   if isinstance(n, ast.Call) for k in n.keywords if k.arg == 'entry_points')
    nodes = {s.split('=')[0].strip(): s.split('=')[1].strip() for s in scripts}
    nodes.pop('chase')
    assert nodes == {n: f'chase_planner.ros.entry:{n}' for n in ALL}
    probe = ('import sys; import chase_planner.ros.entry; '
             'print(" ".join(sorted(m for m in ("rclpy", "numpy", "shapely", "typing", '
             '"chase_planner.core", "chase_planner.ros.spin") if m in sys.modules)))')
    done = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ''


def _entry_probe(ignore_sigint: bool, signum: int) -> subprocess.CompletedProcess:
    """Run a process that installs the handlers, then signals itself while 'importing'."""
    code = ('import os, signal, sys\n'
            f'if {ignore_sigint}: signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
            'from chase_planner.ros import entry\n'
            'entry.install()\n'
            f'os.kill(os.getpid(), {int(signum)})\n'
            'import time; time.sleep(30)\n'
            'print("not stopped")\n'
            'sys.exit(3)\n')
    return subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ))


@pytest.mark.parametrize('ignore_sigint', [False, True])
@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_importing_ends_the_process_at_once(ignore_sigint, signum):
    done = _entry_probe(ignore_sigint, signum)
    assert (done.returncode, done.stdout, done.stderr) == (0, '', '')
