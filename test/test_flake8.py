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

"""ament_flake8 over the whole package, with the ament configuration (as `colcon test` runs it)."""

import os

from ament_flake8.main import main_with_errors
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: colcon output directories and scratch space, should anyone have made them in the checkout
EXCLUDES = ['build', 'install', 'log', 'tmp']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(monkeypatch):
    # ament_flake8 walks the working directory (it skips directories starting with . or _,
    # such as .venv); run it from the package root whatever pytest's working directory
    monkeypatch.chdir(ROOT)
    rc, errors = main_with_errors(argv=['--exclude'] + EXCLUDES)
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)
