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
Test set-up shared by the whole suite: isolation of ROS traffic, Context and executor.

Several test processes run at once on the build machines. Before rclpy is imported anywhere,
discovery is limited to this process (all nodes of a test share one Context, docs/design.md
section 6) and each process gets its own domain id as a second fence.
"""

import os
import random
import sys
import time

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'OFF'
os.environ.pop('ROS_LOCALHOST_ONLY', None)
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import pytest  # noqa: E402

import ros_helpers  # noqa: E402


@pytest.fixture
def context():
    """Yield a fresh, initialized rclpy Context, shut down afterwards."""
    ctx = ros_helpers.make_context()
    try:
        yield ctx
    finally:
        ros_helpers.shutdown_context(ctx)


@pytest.fixture
def executor(context):
    """Yield a SingleThreadedExecutor on ``context``; its nodes are destroyed afterwards."""
    ex = ros_helpers.make_executor(context)
    try:
        yield ex
    finally:
        ros_helpers.shutdown_executor(ex)


@pytest.fixture
def domain(monkeypatch) -> int:
    """Give a test and the subprocesses it starts a random domain id, discovery on this host."""
    domain_id = random.Random(os.getpid() ^ time.time_ns()).randint(1, 200)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return domain_id


@pytest.fixture
def host_context(domain):
    """Yield a Context on :func:`domain`, for nodes that talk to a test's subprocesses."""
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    yield ctx
    rclpy.try_shutdown(context=ctx)
