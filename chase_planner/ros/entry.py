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
The executables' entry points: SIGINT and SIGTERM are taken in charge before anything else.

The console scripts of setup.py call the functions at the end of this module. It imports only
the standard library's ``signal``, ``os``, ``sys`` and ``importlib`` (not even ``typing``; and
the package's empty ``__init__`` modules): the handlers are installed within the first
milliseconds of the package's code, then the node module (numpy, shapely, rclpy, ...) is
imported. What a signal
does at each stage, and why, is docs/design.md section 16:

- ``importing`` (from here to ``rclpy.init``): nothing to clean up exists, the process ends at
  once with code 0 and prints nothing;
- ``starting`` (``rclpy.init`` and the node's construction): the signal is recorded; the node
  is destroyed as soon as it is built, code 0;
- ``spinning``: the signal is recorded and ends the executor's loop within a poll period; the
  node's stop action runs (the planner's hold, the recorder's drain), code 0;
- ``stopping``: recorded and ignored, the shutdown under way finishes.

The handlers replace whatever the process inherited, SIG_IGN included: a background job of a
non-interactive shell inherits SIGINT as ignored, and ``kill -INT`` must still stop it.
"""

import importlib
import os
import signal
import sys

#: the signals every executable takes in charge
SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: the stages of docs/design.md section 16, in order
IMPORTING, STARTING, SPINNING, STOPPING = 'importing', 'starting', 'spinning', 'stopping'

#: the exit code of a run stopped by SIGINT or SIGTERM at any stage (docs/design.md 5.7)
STOPPED = 0


class _Guard:
    """The process's one record of the stage and of the first signal received."""

    def __init__(self) -> None:
        self.stage: str | None = None       # None: the handlers are not installed
        self.received: int | None = None
        self.previous: dict[int, object] = {}


_GUARD = _Guard()


def _on_signal(signum: int, frame: object) -> None:
    if _GUARD.stage == IMPORTING:
        # nothing exists yet that a clean stop would have to close: no context, no file
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # noqa: B902  (a closed stream: nothing to flush)
                pass
        os._exit(STOPPED)
    # the main loop polls it: a Python handler runs only between the main thread's bytecodes,
    # so it cannot cut short a wait that is under way anyway
    if _GUARD.received is None:
        _GUARD.received = signum


def install(stage: str = IMPORTING) -> bool:
    """
    Install the SIGINT and SIGTERM handlers, whatever the process inherited (SIG_IGN too).

    :param stage: the stage to enter when they are installed now
    :return: True when this call installed them, False when they already were
    """
    if _GUARD.stage is not None:
        return False
    for signum in SIGNALS:
        _GUARD.previous[signum] = signal.signal(signum, _on_signal)
    _GUARD.stage = stage
    return True


def uninstall() -> None:
    """Put back the handlers :func:`install` replaced and forget any signal received."""
    if _GUARD.stage is None:
        return
    for signum, old in _GUARD.previous.items():
        signal.signal(signum, old if old is not None else signal.SIG_DFL)
    _GUARD.__init__()


def enter(stage: str) -> None:
    """
    Enter a stage (``starting``, ``spinning``, ``stopping``).

    :param stage: one of the stages above
    """
    _GUARD.stage = stage


def stage() -> str | None:
    """Return the current stage, None when the handlers are not installed."""
    return _GUARD.stage


def received() -> int | None:
    """Return the first SIGINT or SIGTERM received since :func:`install`, else None."""
    return _GUARD.received


def run(module: str) -> int:
    """
    Take charge of the signals, import ``module`` and return its ``main()``'s exit code.

    :param module: the node module, e.g. ``chase_planner.ros.planner_node``
    """
    install()
    return importlib.import_module(module).main()


def planner() -> int:
    """Run the planning node: the console script ``planner``."""
    return run('chase_planner.ros.planner_node')


def target_emulator() -> int:
    """Run the target emulator: the console script ``target_emulator``."""
    return run('chase_planner.ros.target_emulator_node')


def obstacle_map() -> int:
    """Run the obstacle map: the console script ``obstacle_map``."""
    return run('chase_planner.ros.obstacle_map_node')


def recorder() -> int:
    """Record the chase topics: the console script ``recorder``."""
    return run('chase_planner.ros.recorder_node')


def fleet() -> int:
    """Run the fleet node: the console script ``fleet``."""
    return run('chase_planner.ros.fleet_node')
