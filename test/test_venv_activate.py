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
``. .venv/bin/activate`` gives a shell what ``make`` gives its commands: ``AMENT_PREFIX_PATH``.

With the ROS 2 wheels also ``LD_LIBRARY_PATH`` and the wheels' guard variable, so that the
interpreter starts once, not twice (docs/design.md section 6); ``make`` itself is checked by
the test process, which ``make test`` started.

The tests source the activate script of the venv they run in (the one ``tools/setup_venv.sh``
made) in a bash that starts without the venv on ``PATH`` and without ``AMENT_PREFIX_PATH``, as a
user's shell does.
"""

import os
import pathlib
import subprocess
import sys
from typing import Dict, List, Optional

import pytest

VENV = pathlib.Path(sys.prefix)
ACTIVATE = VENV / 'bin' / 'activate'
#: what a user runs to find the package's share directory
LOOKUP = ('from ament_index_python.packages import get_package_share_directory as g; '
          'print(g("chase_planner"))')
UNSET = '<unset>'
#: where tools/setup_venv.sh writes the wheels' library directories (wheels mode only)
LD_FILE = VENV / '.chase-ld-library-path'
#: the wheels' bootstrapper re-executes a process whose environment lacks it
GUARD = '_ROS_WHEELS_BOOTSTRAP_COMPLETE'

pytestmark = pytest.mark.skipif(
    not (VENV / '.chase-setup-key').is_file(),
    reason='not running in a virtual environment made by tools/setup_venv.sh')


def user_env(ament_prefix_path: Optional[str]) -> Dict[str, str]:
    """
    Return the environment of a shell that has not activated the venv.

    :param ament_prefix_path: the value of ``AMENT_PREFIX_PATH`` it has, None for unset
    """
    env = {k: v for k, v in os.environ.items()
           if k not in ('VIRTUAL_ENV', 'AMENT_PREFIX_PATH', 'LD_LIBRARY_PATH', GUARD)
           and not k.startswith('_CHASE_')}
    venv_bin = str(VENV / 'bin')
    env['PATH'] = os.pathsep.join(p for p in env.get('PATH', '').split(os.pathsep)
                                  if p and os.path.realpath(p) != os.path.realpath(venv_bin))
    if ament_prefix_path is not None:
        env['AMENT_PREFIX_PATH'] = ament_prefix_path
    return env


def bash(script: str, env: Dict[str, str]) -> List[str]:
    """
    Run ``script`` in bash with ``$0`` the activate script; return its output lines.

    :param script: the bash commands
    :param env: the environment
    """
    done = subprocess.run(['bash', '-c', script, str(ACTIVATE)], env=env, text=True,
                          capture_output=True, timeout=120, stdin=subprocess.DEVNULL)
    assert done.returncode == 0, f'bash exited {done.returncode}:\n{done.stdout}\n{done.stderr}'
    return done.stdout.splitlines()


def test_activated_shell_finds_the_package_share_directory():
    lines = bash(f'. "$0" && python -c \'{LOOKUP}\'', user_env(None))
    assert pathlib.Path(lines[-1]).resolve() == (VENV / 'share' / 'chase_planner').resolve()


def test_without_activation_the_lookup_fails():
    """The check above is not vacuous: the plain shell does not find the package."""
    env = user_env(None)
    done = subprocess.run([str(VENV / 'bin' / 'python'), '-c', LOOKUP], env=env, text=True,
                          capture_output=True, timeout=120, stdin=subprocess.DEVNULL)
    assert done.returncode != 0


@pytest.mark.parametrize('before', [None, '', '/opt/ros/jazzy', '/a/b:/c/d'])
def test_activate_prepends_the_venv_and_deactivate_restores(before):
    show = 'printf "%s\\n" "${AMENT_PREFIX_PATH-' + UNSET + '}"'
    lines = bash(f'. "$0" && printf "%s\\n" "$VIRTUAL_ENV" && {show} && '
                 f'. "$0" && {show} && deactivate && {show}', user_env(before))
    venv, first, second, after = lines
    expected = venv + (':' + before if before else '')
    assert first == expected
    assert second == expected, 'activating twice must not add the venv twice'
    assert after == (UNSET if before is None else before)


def interpreter_starts(stderr: str) -> int:
    """Count the interpreter start-ups in the output of ``python -X importtime``."""
    # every start-up imports encodings first, before site and its .pth files
    return sum(1 for line in stderr.splitlines() if line.rstrip().endswith('| encodings'))


def test_activated_shell_starts_the_interpreter_once():
    """No re-execution by the wheels' bootstrapper in an activated shell (one import of site)."""
    done = subprocess.run(['bash', '-c', '. "$0" && python -X importtime -c pass', str(ACTIVATE)],
                          env=user_env(None), text=True, capture_output=True, timeout=120,
                          stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stderr
    assert interpreter_starts(done.stderr) == 1


def test_the_count_of_start_ups_sees_a_re_execution():
    """The check above is not vacuous: without the guard the wheels start the interpreter twice."""
    if not LD_FILE.is_file():
        pytest.skip('a sourced ROS 2: no wheels, no re-execution')
    done = subprocess.run([str(VENV / 'bin' / 'python'), '-X', 'importtime', '-c', 'pass'],
                          env=user_env(None), text=True, capture_output=True, timeout=120,
                          stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stderr
    assert interpreter_starts(done.stderr) == 2


@pytest.mark.parametrize('before', [None, '/a/b'])
def test_activate_sets_the_wheels_libraries_and_deactivate_restores(before):
    if not LD_FILE.is_file():
        pytest.skip('a sourced ROS 2: activate leaves LD_LIBRARY_PATH alone')
    env = user_env(None)
    if before is not None:
        env['LD_LIBRARY_PATH'] = before
    show = ('printf "%s %s\\n" "${LD_LIBRARY_PATH-' + UNSET + '}" '
            '"${' + GUARD + '-' + UNSET + '}"')
    first, second, after = bash(f'. "$0" && {show} && . "$0" && {show} && deactivate && {show}',
                                env)
    libs = LD_FILE.read_text().strip()
    expected = (libs + (':' + before if before else '')) + ' 1'
    assert first == expected
    assert second == expected, 'activating twice must not add the libraries twice'
    assert after == f'{before or UNSET} {UNSET}'


def test_make_test_starts_the_interpreter_once():
    """
    ``make test`` set LD_LIBRARY_PATH and the guard: this process was not re-executed.

    The bootstrapper puts the directories in the order of a Python set (hash-randomised); the
    Makefile in the order of LD_FILE, the venv's lib first.
    """
    if 'MAKELEVEL' not in os.environ:
        pytest.skip('not run by make')
    if not LD_FILE.is_file():
        pytest.skip('a sourced ROS 2: no wheels, no re-execution')
    assert os.environ.get(GUARD) == '1'
    libs = LD_FILE.read_text().strip()
    assert (os.environ.get('LD_LIBRARY_PATH', '') + ':').startswith(libs + ':')
