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
The worker pool of the benchmarks that spread their jobs over processes (methods, intercept).

A job whose worker process died (killed, out of memory) is handed to ``died`` with the error,
so that the part can record it as runs not done instead of ending; any other exception of a
job is re-raised in this process (a bug: the part fails, its section says why). The workers
ignore SIGINT: Ctrl-C reaches this process alone, which cancels the jobs not yet started and
stops, instead of every worker printing a KeyboardInterrupt traceback.
"""

from concurrent.futures import as_completed, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import signal
from typing import Callable, Iterator, Sequence, Tuple, TypeVar

__all__ = ['run_pool']

J = TypeVar('J')
R = TypeVar('R')


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_pool(fn: Callable[[J], R], jobs: Sequence[J], workers: int,
             died: Callable[[J, BaseException], R]) -> Iterator[Tuple[J, R]]:
    """
    Yield (job, result) for every job as it completes on ``workers`` processes.

    :param fn: the job function (picklable: a module-level function).
    :param died: the result of a job whose worker process died, from the job and the error.
    """
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
    try:
        futures = {pool.submit(fn, job): job for job in jobs}
        for future in as_completed(futures):
            job = futures[future]
            try:
                got = future.result()
            except BrokenProcessPool as exc:
                got = died(job, exc)
            yield job, got
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
