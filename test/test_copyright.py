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
Every Python file of the package starts with the project's Apache-2.0 license header.

ament_copyright has no wheel on the package index, so this is the project's own check of what it
would enforce: the header below (any year, or range of years), optionally after a shebang line.
"""

import os
import re

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: colcon output directories and scratch space, should anyone have made them in the checkout
EXCLUDED_DIRS = {'build', 'install', 'log', 'tmp'}

COPYRIGHT = re.compile(r'# Copyright \d{4}(-\d{4})? chase_planner developers')
LICENSE_LINES = [
    '#',
    '# Licensed under the Apache License, Version 2.0 (the "License");',
    '# you may not use this file except in compliance with the License.',
    '# You may obtain a copy of the License at',
    '#',
    '#     http://www.apache.org/licenses/LICENSE-2.0',
    '#',
    '# Unless required by applicable law or agreed to in writing, software',
    '# distributed under the License is distributed on an "AS IS" BASIS,',
    '# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.',
    '# See the License for the specific language governing permissions and',
    '# limitations under the License.',
]


def python_files(root):
    """
    List the .py files under ``root`` the way the ament linters select them.

    :param root: directory to walk
    :returns: sorted paths; directories starting with ``.`` or ``_`` (``.venv``,
        ``__pycache__``) and colcon's output directories are skipped
    """
    found = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames
                       if d[0] not in '._' and not (dirpath == root and d in EXCLUDED_DIRS)]
        found.extend(os.path.join(dirpath, f) for f in filenames if f.endswith('.py'))
    return sorted(found)


def header_problem(path):
    """
    Say what is wrong with the license header of one file.

    :param path: file to check
    :returns: ``None`` when the file starts with the header, else a one-line description
    """
    with open(path, encoding='utf-8') as stream:
        lines = stream.read().splitlines()
    if lines and lines[0].startswith('#!'):
        lines = lines[1:]
    if not lines or not COPYRIGHT.fullmatch(lines[0]):
        return 'line 1 is not "# Copyright <year> chase_planner developers"'
    for number, expected in enumerate(LICENSE_LINES, start=2):
        if number > len(lines) or lines[number - 1] != expected:
            return f'line {number} is not {expected!r}'
    return None


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    files = python_files(ROOT)
    problems = [f'{os.path.relpath(path, ROOT)}: {problem}'
                for path in files for problem in [header_problem(path)] if problem]
    assert problems == [], \
        f'{len(problems)} of {len(files)} files lack the license header:\n' + '\n'.join(problems)


def test_copyright_sees_the_package():
    files = {os.path.relpath(path, ROOT) for path in python_files(ROOT)}
    for expected in ('setup.py', os.path.join('chase_planner', '__init__.py'),
                     os.path.join('test', 'test_copyright.py')):
        assert expected in files


def test_copyright_check_rejects_bad_headers(tmp_path):
    good = '\n'.join(['# Copyright 2026 chase_planner developers'] + LICENSE_LINES) + '\n'
    cases = {
        'good.py': good + '"""Doc."""\n',
        'shebang.py': '#!/usr/bin/env python3\n' + good,
        'range.py': good.replace('2026', '2025-2026', 1),
        'empty.py': '',
        'missing.py': '"""No header."""\n',
        'other_holder.py': good.replace('chase_planner developers', 'Someone Else'),
        'truncated.py': '\n'.join(good.splitlines()[:8]) + '\n',
        'changed.py': good.replace('Version 2.0', 'Version 3.0'),
    }
    for name, text in cases.items():
        (tmp_path / name).write_text(text, encoding='utf-8')
    verdicts = {name: header_problem(str(tmp_path / name)) for name in cases}
    assert [name for name, problem in verdicts.items() if problem is None] == \
        ['good.py', 'shebang.py', 'range.py']
    assert verdicts['changed.py'] == f'line 3 is not {LICENSE_LINES[1]!r}'
    assert verdicts['truncated.py'].startswith('line 9 ')
