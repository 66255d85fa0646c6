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

"""Exceptions shared by the core, the file formats and the command line."""


class ChaseError(Exception):
    """Base class of the package's own errors."""


class UsageError(ChaseError):
    """Bad arguments or input: reported as one line, exit code 2."""


class MapError(UsageError, ValueError):
    """A map or obstacle polygon that cannot be used; the message names the feature."""
