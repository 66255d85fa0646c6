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
Pin every package of requirements*.in, for several Python versions at once.

Usage (from the repository root; one interpreter per supported Python minor version)::

    python3 tools/lock_requirements.py python3.10 python3.11 python3.12 python3.13

For each interpreter a throw-away virtual environment asks pip to resolve (``--dry-run``,
nothing is installed) ``requirements.in`` alone and together with ``requirements-ros.in``.
The resolved versions are written to ``requirements.txt`` (what ``requirements.in`` needs, minus
numpy) and ``requirements-ros.txt`` (the rest: the ROS 2 wheels and their dependencies), with a
``python_version`` marker wherever the versions differ between the interpreters.
"""

import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAIN_IN = 'requirements.in'
ROS_IN = 'requirements-ros.in'
#: packages that go with the ROS 2 wheels although requirements.in needs them too
ROS_SIDE = {'numpy'}


class LockError(Exception):
    """A resolution failed; the message is one line."""


def canonical(name):
    """
    Return the PEP 503 normalised form of a distribution name.

    :param name: distribution name as found in metadata
    :returns: lower-case name with runs of ``-_.`` replaced by ``-``
    """
    return re.sub(r'[-_.]+', '-', name).lower()


def resolve(python, requirement_files, workdir):
    """
    Resolve requirement files with pip in a fresh virtual environment of ``python``.

    :param python: interpreter that owns the throw-away virtual environment
    :param requirement_files: paths passed to pip as ``-r``
    :param workdir: scratch directory
    :returns: ``(python_minor, {canonical name: version})``
    """
    env_dir = os.path.join(workdir, 'venv')
    if not os.path.isdir(env_dir):
        try:
            subprocess.run([python, '-m', 'venv', env_dir], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        except (OSError, subprocess.CalledProcessError) as exc:
            raise LockError(f'{python}: cannot create a virtual environment ({exc})')
    env_python = os.path.join(env_dir, 'bin', 'python')
    minor = subprocess.run(
        [env_python, '-c', 'import sys; print("%d.%d" % sys.version_info[:2])'],
        check=True, capture_output=True, text=True).stdout.strip()
    report = os.path.join(workdir, 'report.json')
    cmd = [env_python, '-m', 'pip', 'install', '--dry-run', '--ignore-installed', '--quiet',
           '--report', report]
    for path in requirement_files:
        cmd += ['-r', path]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        errors = [line for line in done.stderr.splitlines() if line.startswith('ERROR')]
        reason = errors[-1] if errors else f'pip exited with {done.returncode}'
        raise LockError(f'Python {minor}: {reason[:300]}')
    with open(report, encoding='utf-8') as stream:
        installs = json.load(stream)['install']
    return minor, {canonical(item['metadata']['name']): item['metadata']['version']
                   for item in installs}


def pin_lines(names, per_python):
    """
    Build ``name==version [; marker]`` lines.

    :param names: canonical names to pin
    :param per_python: list of ``(python_minor, {name: version})``, sorted by Python version
    :returns: sorted list of requirement lines
    """
    minors = [minor for minor, _ in per_python]
    lines = []
    for name in sorted(names):
        runs = []   # [version, first index, last index]
        for index, (_, versions) in enumerate(per_python):
            version = versions.get(name)
            if version is None:
                continue
            if runs and runs[-1][0] == version and runs[-1][2] == index - 1:
                runs[-1][2] = index
            else:
                runs.append([version, index, index])
        for version, first, last in runs:
            marker = []
            if first > 0:
                marker.append(f'python_version >= "{minors[first]}"')
            if last < len(minors) - 1:
                marker.append(f'python_version < "{minors[last + 1]}"')
            line = f'{name}=={version}'
            if marker:
                line += ' ; ' + ' and '.join(marker)
            lines.append(line)
    return lines


def write(path, source, minors, lines):
    """
    Write one lock file.

    :param path: output path
    :param source: the ``.in`` file it was generated from
    :param minors: Python versions it was resolved for
    :param lines: requirement lines
    """
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(f'# Generated by tools/lock_requirements.py from {source} for Python '
                     f'{" ".join(minors)}.\n# Do not edit by hand: change {source} and '
                     're-run the tool.\n')
        stream.write(''.join(line + '\n' for line in lines))


def main(argv=None):
    """
    Lock the requirement files; return the exit code.

    :param argv: interpreters to resolve for (default: ``sys.argv[1:]``)
    :returns: 0 on success, 2 on bad input or a failed resolution
    """
    pythons = sys.argv[1:] if argv is None else argv
    if not pythons:
        print('usage: tools/lock_requirements.py PYTHON [PYTHON ...]', file=sys.stderr)
        return 2
    os.chdir(ROOT)
    main_names = set()
    per_python = []
    try:
        for python in pythons:
            with tempfile.TemporaryDirectory() as workdir:
                _, alone = resolve(python, [MAIN_IN], workdir)
                minor, both = resolve(python, [MAIN_IN, ROS_IN], workdir)
            main_names |= set(alone)
            per_python.append((minor, both))
            print(f'Python {minor}: {len(both)} packages', file=sys.stderr)
    except LockError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    per_python.sort(key=lambda item: tuple(int(part) for part in item[0].split('.')))
    minors = [minor for minor, _ in per_python]
    all_names = set().union(*(versions for _, versions in per_python))
    main_names -= ROS_SIDE
    write('requirements.txt', MAIN_IN, minors, pin_lines(main_names, per_python))
    write('requirements-ros.txt', ROS_IN, minors, pin_lines(all_names - main_names, per_python))
    return 0


if __name__ == '__main__':
    sys.exit(main())
