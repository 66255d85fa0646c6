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
The package builds with colcon into what ``ros2 run chase_planner NAME`` needs.

One ``colcon build`` of the checkout into a temporary workspace (never into the repository);
the tests then check the install layout and run an installed executable, after sourcing the
workspace the way a user does.
"""

import ast
import json
import os
import pathlib
import shutil
import subprocess
import sys

from catkin_pkg.package import parse_package
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGE = 'chase_planner'
#: what docs/design.md section 5.1 fixes; the install checks below parse setup.py instead
FIXED_EXECUTABLES = {'planner', 'target_emulator', 'obstacle_map', 'recorder', 'chase', 'fleet'}
#: colcon's default output directories and what setuptools might leave in a source tree
REPO_LITTER = ('build', 'install', 'log', PACKAGE + '.egg-info')
TIMEOUT = 600


def setup_keyword(name):
    """
    Return the literal value of one keyword argument of the ``setup()`` call in setup.py.

    :param name: keyword, e.g. ``entry_points``
    :returns: the value, evaluated with :func:`ast.literal_eval` (setup.py is not run)
    """
    tree = ast.parse((ROOT / 'setup.py').read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup':
            for keyword in node.keywords:
                if keyword.arg == name:
                    return ast.literal_eval(keyword.value)
    raise AssertionError(f'setup.py: no setup({name}=...) with a literal value')


def declared_console_scripts():
    """
    Return the names of the console scripts setup.py declares.

    :returns: list of executable names, in declaration order
    """
    specs = setup_keyword('entry_points')['console_scripts']
    return [spec.split('=', 1)[0].strip() for spec in specs]


def colcon_executable():
    """
    Find colcon next to the running interpreter, else on PATH.

    :returns: path of the colcon executable
    """
    search = os.pathsep.join([os.path.dirname(sys.executable), os.environ.get('PATH', '')])
    found = shutil.which('colcon', path=search)
    if found is None:
        pytest.fail('colcon is not installed (make test installs colcon-core, '
                    'colcon-python-setup-py, colcon-ros and colcon-package-information)')
    return found


def run(cmd, cwd, env, check=True):
    """
    Run a command and capture its output.

    :param cmd: argument list
    :param cwd: working directory
    :param env: environment
    :param check: fail the test, with the output, when the command exits non-zero
    :returns: the :class:`subprocess.CompletedProcess`
    """
    done = subprocess.run([str(part) for part in cmd], cwd=str(cwd), env=env, text=True,
                          capture_output=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    if check and done.returncode != 0:
        pytest.fail(f'{" ".join(map(str, cmd))} exited {done.returncode}\n'
                    f'--- stdout\n{done.stdout}\n--- stderr\n{done.stderr}')
    return done


class Workspace:
    """A colcon workspace outside the repository, built once for this module."""

    def __init__(self, base):
        self.base = base
        self.install = base / 'install'
        self.prefix = self.install / PACKAGE
        self.colcon = colcon_executable()
        self.env = dict(os.environ)
        # no user defaults (~/.colcon) and the logs in the workspace, not in the checkout
        self.env['COLCON_HOME'] = str(base / 'colcon_home')
        self.env['COLCON_LOG_PATH'] = str(base / 'log')

    def colcon_cmd(self, verb, *args):
        """
        Build a colcon command line that keeps its logs in the workspace.

        :param verb: colcon verb, e.g. ``build``
        :param args: further arguments
        :returns: argument list
        """
        return [self.colcon, '--log-base', self.base / 'log', verb, *args]

    def sourced(self, *cmd):
        """
        Build a command that runs ``cmd`` after sourcing the workspace's ``setup.sh``.

        :param cmd: the command and its arguments
        :returns: argument list for ``bash``
        """
        return ['bash', '-c', '. "$0/setup.sh" && exec "$@"', self.install, *cmd]


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    """Build the checkout with colcon once; yield the :class:`Workspace`."""
    ws = Workspace(tmp_path_factory.mktemp('colcon_ws'))
    litter_before = {name for name in REPO_LITTER if (ROOT / name).exists()}
    done = run(ws.colcon_cmd('build', '--base-paths', ROOT, '--build-base', ws.base / 'build',
                             '--install-base', ws.install), cwd=ws.base, env=ws.env, check=False)
    ws.build = done
    ws.litter = {name for name in REPO_LITTER if (ROOT / name).exists()} - litter_before
    if done.returncode != 0:
        pytest.fail(f'colcon build exited {done.returncode}\n--- stdout\n{done.stdout}\n'
                    f'--- stderr\n{done.stderr}')
    yield ws


@pytest.mark.packaging
def test_package_xml_is_valid_format_3_ament_python():
    package = parse_package(str(ROOT))
    package.validate()   # raises InvalidPackage, e.g. on a maintainer e-mail catkin_pkg rejects
    assert package.name == PACKAGE
    assert package.package_format == 3
    assert package.get_build_type() == 'ament_python'


@pytest.mark.packaging
def test_versions_agree():
    package = parse_package(str(ROOT))
    init = ast.parse((ROOT / PACKAGE / '__init__.py').read_text(encoding='utf-8'))
    versions = [node.value.value for node in init.body
                if isinstance(node, ast.Assign) and len(node.targets) == 1
                and getattr(node.targets[0], 'id', None) == '__version__']
    assert [setup_keyword('version'), package.version] == versions * 2


@pytest.mark.packaging
def test_fixed_executables_are_declared():
    declared = declared_console_scripts()
    assert len(declared) == len(set(declared))
    assert set(declared) == FIXED_EXECUTABLES


@pytest.mark.packaging
def test_colcon_test_would_run_pytest():
    # colcon-core's pytest step runs only for packages with pytest among their test extras
    assert 'pytest' in setup_keyword('extras_require')['test']


@pytest.mark.packaging
def test_colcon_lists_an_ament_python_package(workspace):
    done = run(workspace.colcon_cmd('list', '--base-paths', ROOT), cwd=workspace.base,
               env=workspace.env)
    rows = [line.split('\t') for line in done.stdout.splitlines() if line.strip()]
    assert rows == [[PACKAGE, str(ROOT), '(ros.ament_python)']], done.stdout


@pytest.mark.packaging
def test_build_writes_nothing_into_the_repository(workspace):
    assert workspace.litter == set()
    assert (workspace.base / 'log').is_dir()


@pytest.mark.packaging
def test_every_console_script_is_an_executable_in_lib(workspace):
    lib = workspace.prefix / 'lib' / PACKAGE
    declared = declared_console_scripts()
    assert declared
    missing = [name for name in declared
               if not (lib / name).is_file() or not os.access(lib / name, os.X_OK)]
    assert missing == [], f'not executable files in {lib}: {missing}'


@pytest.mark.packaging
def test_ament_index_marker_and_package_xml_are_installed(workspace):
    share = workspace.prefix / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / PACKAGE).is_file()
    installed = share / PACKAGE / 'package.xml'
    assert installed.read_bytes() == (ROOT / 'package.xml').read_bytes()


@pytest.mark.packaging
def test_config_and_maps_are_installed(workspace):
    config = ROOT / 'config'
    sources = sorted(path.relative_to(config) for path in config.rglob('*') if path.is_file())
    maps = [path for path in sources if path.parent == pathlib.Path('maps')
            and path.suffix == '.geojson']
    assert maps, 'config/maps holds no .geojson map to install'
    installed = workspace.prefix / 'share' / PACKAGE / 'config'
    differ = [str(path) for path in sources
              if not (installed / path).is_file()
              or (installed / path).read_bytes() != (config / path).read_bytes()]
    assert differ == [], f'missing or different under {installed}: {differ}'


@pytest.mark.packaging
def test_ament_index_resolves_the_sourced_install(workspace):
    probe = ('import json, chase_planner\n'
             'from ament_index_python.packages import get_package_prefix, '
             'get_package_share_directory\n'
             'print(json.dumps({"prefix": get_package_prefix("chase_planner"), '
             '"share": get_package_share_directory("chase_planner"), '
             '"module": chase_planner.__file__}))\n')
    done = run(workspace.sourced(sys.executable, '-c', probe), cwd=workspace.base,
               env=workspace.env)
    found = json.loads(done.stdout.strip().splitlines()[-1])
    prefix = workspace.prefix.resolve()
    assert pathlib.Path(found['prefix']).resolve() == prefix
    assert pathlib.Path(found['share']).resolve() == prefix / 'share' / PACKAGE
    # the code comes from the install too, not from the checkout
    assert prefix in pathlib.Path(found['module']).resolve().parents


@pytest.mark.packaging
def test_installed_chase_runs(workspace):
    chase = workspace.prefix / 'lib' / PACKAGE / 'chase'
    done = run(workspace.sourced(chase, '--help'), cwd=workspace.base, env=workspace.env)
    assert done.stdout.startswith('usage: chase'), done.stdout
