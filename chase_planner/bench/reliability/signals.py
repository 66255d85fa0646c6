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
Start/signal cycles of the executables: a signal at any moment of start-up stops them cleanly.

Each cycle starts one executable as its own process (its console script, as a user does, on a
domain of its own), waits a seeded random delay, sends SIGINT or SIGTERM and waits for it to
exit. A cycle counts as a hang when the process is still there ``timeout`` seconds after the
signal (it is then killed), as a traceback when its output holds one (the first is kept for the
report); its exit code is counted. The recorder's bag must be readable (``io/bag.py``'s checks)
whenever it was created; the planner, chasing a target this process publishes, must end with a
hold: its last ``chaser/cmd_pose`` at the position of the one before (docs/design.md section
16). Optionally SIGINT is inherited as ignored (``trap '' INT``, as a background job of a
non-interactive shell gets it) and ``busy`` busy loops load the machine.
"""

import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

from chase_planner.bench.recorder import _Env
from chase_planner.bench.reliability.report import met
from chase_planner.io.bag import BagError, read_messages
from chase_planner.io.maps import find_map, load_map

#: the executables cycled (setup.py's console scripts of the nodes)
ALL = ('planner', 'target_emulator', 'obstacle_map', 'recorder', 'fleet')
#: ticks per second of every executable (the issue's set-up)
RATE = 50.0
#: the map every executable loads
MAP = 'single_obstacle'
#: seconds after the signal before a cycle counts as a hang
EXIT_TIMEOUT = 10.0
#: a command within this distance of the one before is a hold, metres
HOLD_TOLERANCE = 1e-9
#: what marks a traceback (or a crash of the interpreter) in a process's output
TRACEBACK_MARKS = ('Traceback (most recent call last)', 'Fatal Python error')
#: the exit code of a run stopped by SIGINT or SIGTERM (docs/design.md 5.7)
CLEAN_EXIT = 0


def command(name: str) -> List[str]:
    """
    Return the command that runs console script ``name`` of this installation.

    :param name: one of :data:`ALL`
    :raises RuntimeError: it is installed neither beside this interpreter nor on PATH
    """
    here = os.path.join(os.path.dirname(sys.executable), name)
    if os.access(here, os.X_OK):
        return [here]
    found = shutil.which(name)
    if found is None:
        raise RuntimeError(f'the console script {name!r} is not installed (make setup)')
    return [found]


def _ros_args(name: str, workdir: str, k: int) -> Tuple[List[str], Optional[str]]:
    """Return the ``--ros-args`` words of one cycle of ``name`` and its bag directory if any."""
    map_file = str(find_map(MAP))
    params = {
        'planner': [f'tick_rate:={RATE}', f'map_file:={map_file}'],
        'target_emulator': [f'rate:={RATE}', f'map_file:={map_file}'],
        'obstacle_map': [f'map_file:={map_file}'],
        'recorder': [],
        'fleet': [f'tick_rate:={RATE}', f'map_file:={map_file}', 'chasers:=2', 'targets:=2'],
    }[name]
    bag = None
    if name == 'recorder':
        bag = os.path.join(workdir, f'bag_{k}')
        params = [f'output:={bag}']
    words = ['--ros-args']
    for p in params:
        words += ['-p', p]
    return words, bag


class _Listener:
    """This process's node: publishes the planner's target, keeps its ``chaser/cmd_pose``."""

    def __init__(self, target: Tuple[float, float]) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from geometry_msgs.msg import PoseStamped
        from chase_planner.ros import qos
        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, signal_handler_options=_no_signals())
        self.node = rclpy.create_node('signal_cycles', context=self.context)
        self._lock = threading.Lock()
        self._commands: List[Tuple[float, float]] = []
        self._last_arrival = 0.0
        self.node.create_subscription(PoseStamped, 'chaser/cmd_pose', self._on_cmd,
                                      qos.CMD_QOS)
        pub = self.node.create_publisher(PoseStamped, 'target/pose', qos.TARGET_PUB_QOS)
        msg = PoseStamped()
        msg.header.frame_id = 'map'
        msg.pose.position.x, msg.pose.position.y = float(target[0]), float(target[1])
        msg.pose.orientation.w = 1.0

        def publish_target() -> None:
            msg.header.stamp = self.node.get_clock().now().to_msg()
            pub.publish(msg)

        self.node.create_timer(0.1, publish_target)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass

    def _on_cmd(self, msg: Any) -> None:
        with self._lock:
            self._commands.append((msg.pose.position.x, msg.pose.position.y))
            self._last_arrival = time.monotonic()

    def reset(self) -> None:
        """Forget the commands received so far."""
        with self._lock:
            self._commands = []

    def commands(self, quiet: float = 0.3, limit: float = 3.0) -> List[Tuple[float, float]]:
        """Return the commands received, once none arrived for ``quiet`` seconds."""
        deadline = time.monotonic() + limit
        while time.monotonic() < deadline:
            with self._lock:
                if time.monotonic() - self._last_arrival >= quiet:
                    return list(self._commands)
            time.sleep(0.05)
        with self._lock:
            return list(self._commands)

    def wait_commands(self, count: int, proc: subprocess.Popen, limit: float) -> None:
        """Wait until ``count`` commands have arrived (or ``proc`` ended, or ``limit`` s)."""
        deadline = time.monotonic() + limit
        while time.monotonic() < deadline and proc.poll() is None:
            with self._lock:
                if len(self._commands) >= count:
                    return
            time.sleep(0.01)

    def close(self) -> None:
        """Stop spinning and shut the context down."""
        self._rclpy.try_shutdown(context=self.context)
        self._thread.join(5.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def _no_signals() -> Any:
    from rclpy.signals import SignalHandlerOptions
    return SignalHandlerOptions.NO


def _traceback(text: str) -> Optional[str]:
    """Return the first traceback (or interpreter crash) in ``text`` and what follows it."""
    at = [text.find(m) for m in TRACEBACK_MARKS if m in text]
    return text[min(at):][:4000] if at else None


def _bag_state(bag: Optional[str]) -> Tuple[str, Optional[str]]:
    """Return ``none`` (never created), ``readable`` or ``unreadable`` and the reason."""
    if bag is None or not os.path.exists(bag):
        return 'none', None
    try:
        for _ in read_messages(bag):
            pass
    except BagError as exc:
        return 'unreadable', str(exc)
    return 'readable', None


#: a ``spinning`` delay: this long after the node's first log line (and, for the planner, after
#: two of its commands have arrived), seconds
SPINNING_AFTER = 0.3
#: the events a delay may count from
EVENTS = ('start', 'armed', 'importing', 'logged', 'spinning')
#: a shared object every node module loads early in its imports (numpy's core), long before
#: ``rclpy.init``: an ``importing`` delay counts from its appearance in the process
IMPORTING_MARK = b'_multiarray_umath'


def _parse_delay(delay: Any) -> Tuple[float, str]:
    """Return (seconds, event) of a delay: a number, ``EVENT`` or ``EVENT+SECONDS``."""
    if isinstance(delay, str):
        head, _, tail = delay.partition('+')
        if head not in EVENTS:
            raise ValueError(f'delay {delay!r}: a number of seconds, or one of '
                             f'{", ".join(EVENTS)}, optionally +SECONDS')
        return (float(tail) if tail else (SPINNING_AFTER if head == 'spinning' else 0.0)), head
    return float(delay), 'start'


def armed(pid: int) -> Optional[bool]:
    """
    Say whether process ``pid`` catches SIGTERM: the package's handlers are in (Linux).

    Python itself catches SIGINT but not SIGTERM, and ``ros/entry.py`` installs both at once;
    so SIGTERM caught means the package's first line has run.

    :return: True or False, None when ``/proc/<pid>/status`` cannot be read
    """
    try:
        with open(f'/proc/{pid}/status', encoding='ascii') as f:
            for line in f:
                if line.startswith('SigCgt:'):
                    return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    except (OSError, ValueError):
        return None
    return None


def importing(pid: int) -> bool:
    """Say whether :data:`IMPORTING_MARK` is mapped into process ``pid`` (Linux)."""
    try:
        with open(f'/proc/{pid}/maps', 'rb') as f:
            return IMPORTING_MARK in f.read()
    except OSError:
        return False


def _wait(done: Any, proc: subprocess.Popen, limit: float) -> None:
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline and proc.poll() is None and not done():
        time.sleep(0.005)


def _logged(name: str, log: str) -> Any:
    """Return a check: the node's first log line (the end of its construction) is in ``log``."""
    mark = f'[{name}]:'.encode()

    def check() -> bool:
        with open(log, 'rb') as f:
            return mark in f.read()
    return check


def one_cycle(name: str, signum: int, ignore_sigint: bool, delay: Any, workdir: str, k: int,
              listener: Optional[_Listener] = None,
              timeout: float = EXIT_TIMEOUT) -> Dict[str, Any]:
    """
    Start ``name``, send ``signum`` after ``delay``, and say how it ended.

    :param delay: seconds after the start; or an event, optionally ``+SECONDS`` after it:
        ``armed``, the package's handlers are in (:func:`armed`); ``importing``, numpy's core
        is loaded (:func:`importing`: the node module's imports are under way, whoever handles
        the signals); ``logged``, the node's first log line, which it writes at the end of
        its construction, just before it spins; ``spinning``, :data:`SPINNING_AFTER` after
        that line and, for the planner, after two of its commands have arrived
    :param listener: for the planner, the node that publishes its target and keeps its commands
    :return: ``delay``, ``armed`` (the handlers were in when the signal was sent; None:
        unknown), ``code`` (None for a hang), ``hang`` (None, ``lost``: a second signal ended
        it, ``stuck``: killed), ``traceback`` (text or None), ``bag`` / ``bag_error``
        (recorder), ``commands`` and ``hold`` (planner: True / False, None without two
        commands)
    """
    words, bag = _ros_args(name, workdir, k)
    cmd = command(name) + words
    if ignore_sigint:
        # the shell's trap '' sets SIG_IGN, which exec keeps: what a background job inherits
        cmd = ['/bin/sh', '-c', 'trap "" INT; exec "$@"', 'sh'] + cmd
    if listener is not None:
        listener.reset()
    log = os.path.join(workdir, f'out_{k}.txt')
    seconds, event = _parse_delay(delay)
    with open(log, 'wb') as out:
        proc = subprocess.Popen(cmd, env=dict(os.environ), stdin=subprocess.DEVNULL,
                                stdout=out, stderr=subprocess.STDOUT)
        limit = timeout * 3
        if event == 'armed':
            _wait(lambda: armed(proc.pid) is not False, proc, limit)
        elif event == 'importing':
            _wait(lambda: importing(proc.pid), proc, limit)
        elif event in ('logged', 'spinning'):
            _wait(_logged(name, log), proc, limit)
        if event == 'spinning' and listener is not None:
            listener.wait_commands(2, proc, limit)
        time.sleep(seconds)
        was_armed = armed(proc.pid)
        hang = None
        proc.send_signal(signum)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            # a signal that never reached a handler is lost: a second one then ends it
            proc.send_signal(signum)
            try:
                proc.wait(timeout)
                hang = 'lost'
            except subprocess.TimeoutExpired:
                hang = 'stuck'
                proc.kill()
                proc.wait(10)
    with open(log, encoding='utf-8', errors='replace') as f:
        text = f.read()
    os.remove(log)
    row: Dict[str, Any] = {'delay': _shown(delay), 'signal': int(signum), 'armed': was_armed,
                           'hang': hang, 'code': None if hang else proc.returncode,
                           'traceback': _traceback(text)}
    if name == 'recorder':
        row['bag'], row['bag_error'] = _bag_state(bag)
        if bag is not None and os.path.isdir(bag):
            shutil.rmtree(bag, ignore_errors=True)
    if listener is not None:
        got = listener.commands()
        row['commands'] = len(got)
        row['hold'] = None if len(got) < 2 else (
            max(abs(got[-1][0] - got[-2][0]), abs(got[-1][1] - got[-2][1])) <= HOLD_TOLERANCE)
    return row


def _shown(delay: Any) -> str:
    return delay if isinstance(delay, str) else f'{delay:.3f} s'


def _empty_counts() -> Dict[str, Any]:
    return {'cycles': 0, 'hangs': 0, 'lost': 0, 'tracebacks': 0, 'codes': {},
            'unclean_codes': 0, 'ended_by_signal': 0, 'first_traceback': None,
            'first_traceback_early': False,
            'failures': [], 'early': {'cycles': 0, 'failures': 0},
            'bags': {'none': 0, 'readable': 0, 'unreadable': 0},
            'holds': {'hold': 0, 'not_hold': 0, 'fewer_than_2': 0}}


def _count(c: Dict[str, Any], row: Dict[str, Any], what: str) -> None:
    c['cycles'] += 1
    early = row['armed'] is False
    if early:
        c['early']['cycles'] += 1
    bad = []
    if row['hang']:
        c['hangs'] += 1
        c['lost'] += row['hang'] == 'lost'
        bad.append(f"hang ({row['hang']})")
    else:
        code = row['code']
        c['codes'][str(code)] = c['codes'].get(str(code), 0) + 1
        if code == -row['signal'] and early:
            # the signal's default action: it came before the package's first line ran
            # (the interpreter's own start-up; docs/design.md section 16)
            c['ended_by_signal'] += 1
        elif code != CLEAN_EXIT:
            c['unclean_codes'] += 1
            bad.append(f'exit {code}')
    if row['traceback'] is not None:
        c['tracebacks'] += 1
        last = row['traceback'].strip().splitlines()[-1]
        bad.append(f'traceback ({last[:80]})')
        # keep the first, or the first after the handlers were in: that one is the package's
        if c['first_traceback'] is None or (c['first_traceback_early'] and not early):
            when = ', before the handlers were in' if early else ''
            c['first_traceback'] = f'{what}, delay {row["delay"]}{when}:\n{row["traceback"]}'
            c['first_traceback_early'] = early
    if 'bag' in row:
        c['bags'][row['bag']] += 1
        if row['bag'] == 'unreadable':
            bad.append(f'bag unreadable: {row["bag_error"]}')
    if 'hold' in row:
        key = {True: 'hold', False: 'not_hold', None: 'fewer_than_2'}[row['hold']]
        c['holds'][key] += 1
        if row['hold'] is False:
            bad.append('last command not a hold')
    if bad:
        c['early']['failures'] += early
        when = ' (before the handlers were in)' if early else ''
        c['failures'].append(f'{what}, delay {row["delay"]}{when}: {", ".join(bad)}')


def run_signal_cycles(cycles: int, seed: int = 0, max_delay: float = 3.0, busy: int = 2,
                      executables: Sequence[str] = ALL,
                      ignore_sigint_modes: Sequence[bool] = (False, True),
                      signals: Sequence[str] = ('SIGINT', 'SIGTERM'),
                      delays: Optional[Sequence[Any]] = None,
                      timeout: float = EXIT_TIMEOUT, after: str = 'start') -> Dict[str, Any]:
    """
    Run ``cycles`` start/signal cycles per executable, signal and SIGINT mode.

    :param cycles: cycles of each (executable, signal, mode)
    :param seed: seed of the delays
    :param max_delay: the delays are uniform in [0, max_delay] seconds
    :param busy: busy loops (processes) running meanwhile
    :param executables: names among :data:`ALL`
    :param ignore_sigint_modes: False: SIGINT at its default; True: inherited as ignored
    :param signals: signal names
    :param delays: the delays themselves instead of random ones, used in turn over each
        executable's cycles (in the order signal, mode, cycle); seconds, ``logged``,
        ``logged+SECONDS`` or ``spinning`` (see :func:`one_cycle`), e.g. one per stage
    :param timeout: seconds after the signal before a cycle counts as a hang
    :param after: the event the random delays count from (``start``, ``armed``, ``importing``,
        ``logged``; see :func:`one_cycle`), e.g. ``logged`` to signal running nodes
    :return: ``executables``: per name the counts (cycles, hangs, tracebacks, exit codes, bags
        for the recorder, holds for the planner, the first traceback and every failure), and
        the settings
    """
    _parse_delay(after)
    unknown = [n for n in executables if n not in ALL]
    if unknown:
        raise ValueError(f'unknown executables {unknown}: choose from {", ".join(ALL)}')
    rng = random.Random(seed)
    result: Dict[str, Any] = {
        'settings': {'cycles': cycles, 'seed': seed, 'max_delay': max_delay, 'busy': busy,
                     'signals': list(signals), 'ignore_sigint_modes': list(ignore_sigint_modes),
                     'delays': None if delays is None else list(delays), 'rate': RATE,
                     'map': MAP, 'timeout': timeout, 'after': after},
        'executables': {n: _empty_counts() for n in executables}}
    target = load_map(find_map(MAP)).scenario.target
    loops = [subprocess.Popen([sys.executable, '-c', 'while True: pass'],
                              stdin=subprocess.DEVNULL) for _ in range(busy)]
    start = time.monotonic()
    try:
        with _Env(), tempfile.TemporaryDirectory(prefix='chase-signals-') as workdir:
            listener = _Listener(target) if 'planner' in executables else None
            try:
                k = 0
                for name in executables:
                    j = 0
                    for sig in signals:
                        for ignored in ignore_sigint_modes:
                            for _ in range(cycles):
                                delay = (delays[j % len(delays)] if delays
                                         else rng.uniform(0.0, max_delay))
                                if not delays and after != 'start':
                                    delay = f'{after}+{delay:.3f}'
                                j += 1
                                row = one_cycle(name, getattr(signal, sig), ignored, delay,
                                                workdir, k,
                                                listener if name == 'planner' else None,
                                                timeout)
                                k += 1
                                mode = 'SIGINT ignored' if ignored else 'SIGINT default'
                                _count(result['executables'][name], row, f'{sig}, {mode}')
            finally:
                if listener is not None:
                    listener.close()
    finally:
        for p in loops:
            p.kill()
            p.wait(10)
    result['seconds'] = time.monotonic() - start
    return result


def to_markdown(result: Dict[str, Any]) -> str:
    """Return the counts of :func:`run_signal_cycles` as a Markdown table and notes."""
    s = result['settings']
    modes = ', '.join('inherited ignored' if m else 'default' for m in s['ignore_sigint_modes'])
    delays = (f"uniform 0-{s['max_delay']:g} s after {s.get('after', 'start')}"
              if not s['delays'] else str(s['delays']))
    lines = [
        f"{s['cycles']} cycle(s) per executable, signal ({', '.join(s['signals'])}) and SIGINT "
        f'mode ({modes}), delays {delays}, '
        f"seed {s['seed']}, {s['busy']} busy loop(s), {s['rate']:g} Hz, map {s['map']}, "
        f"hang = not exited {s['timeout']:g} s after the signal.",
        '',
        "A clean cycle: exit code 0 (or, signalled before the package's handlers were in, "
        "ended by that signal), no traceback, no hang, the recorder's bag readable, the "
        "planner's last command a hold. 'Early': signalled before the handlers were in (the "
        "interpreter's own start-up, SIGTERM not yet caught: docs/design.md section 16); "
        "'late' failures are the package's. A hang is 'lost' when a second signal ended it.",
        '',
        '| executable | cycles | early | clean | failures early / late | hangs (lost) '
        '| tracebacks | other exit codes | exit codes | bags readable / unreadable / none '
        '| last command a hold / not / < 2 commands |',
        '|---|---|---|---|---|---|---|---|---|---|---|']
    for name, c in result['executables'].items():
        clean = c['cycles'] - len(c['failures'])
        early = c['early']['failures']
        codes = ', '.join(f'{k}: {v}' for k, v in sorted(c['codes'].items()))
        bags = ('{readable} / {unreadable} / {none}'.format(**c['bags'])
                if name == 'recorder' else '')
        holds = ('{hold} / {not_hold} / {fewer_than_2}'.format(**c['holds'])
                 if name == 'planner' else '')
        lines.append(f"| {name} | {c['cycles']} | {c['early']['cycles']} | {clean} "
                     f"| {early} / {len(c['failures']) - early} | {c['hangs']} ({c['lost']}) "
                     f"| {c['tracebacks']} | {c['unclean_codes']} | {codes} | {bags} | {holds} |")
    for name, c in result['executables'].items():
        if c['first_traceback']:
            lines += ['', f'First traceback of {name} ({c["first_traceback"].splitlines()[0]}):',
                      '', '```', *c['first_traceback'].splitlines()[1:40], '```']
    for name, c in result['executables'].items():
        if c['failures']:
            lines += ['', f'{name}: ' + '; '.join(c['failures'][:20])
                      + (f' (and {len(c["failures"]) - 20} more)' if len(c['failures']) > 20
                         else '')]
    return '\n'.join(lines) + '\n'


def goals(r: Dict[str, Any]) -> List[Tuple[str, str]]:
    """
    Return the signal part's rows of the goals table: (goal, result).

    The goal is judged on the cycles signalled after the package's handlers were in; those
    signalled during the interpreter's own start-up are counted beside it (docs/design.md
    section 16 says why no package code can answer them).
    """
    ex = r['executables'].values()
    cycles = sum(c['cycles'] for c in ex)
    early = sum(c['early']['cycles'] for c in ex)
    late_failures = sum(len(c['failures']) - c['early']['failures'] for c in ex)
    early_failures = sum(c['early']['failures'] for c in ex)
    hangs = sum(c['hangs'] for c in ex)
    tracebacks = sum(c['tracebacks'] for c in ex)
    rows = [('start/SIGINT and start/SIGTERM at any moment: 0 hangs, 0 tracebacks, exit 0 '
             '(signalled after the handlers were in)',
             f'{late_failures} failure(s) in {cycles - early} cycle(s); all cycles: {hangs} '
             f'hang(s), {tracebacks} traceback(s); signalled during the start-up of the '
             f'interpreter: {early} cycle(s), {early_failures} of them failed: '
             f'{met(late_failures == 0)}')]
    if 'recorder' in r['executables']:
        b = r['executables']['recorder']['bags']
        rows.append(('every bag of the recorder readable',
                     f'{b["readable"]} readable, {b["unreadable"]} unreadable, {b["none"]} '
                     f'not yet created: {met(b["unreadable"] == 0)}'))
    if 'planner' in r['executables']:
        h = r['executables']['planner']['holds']
        rows.append(('the last cmd_pose of the planner a hold',
                     f'{h["hold"]} holds, {h["not_hold"]} not, {h["fewer_than_2"]} with fewer '
                     f'than 2 commands: {met(h["not_hold"] == 0)}'))
    return rows


def section(r: Dict[str, Any]) -> List[str]:
    """Return the signal part's section of the report (markdown lines, a blank line first)."""
    return ['', '## Signals at any moment of start-up (item 1)', '',
            to_markdown(r).rstrip('\n'), '',
            f'{r["seconds"]:.0f} s.']
