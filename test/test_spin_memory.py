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
``spin_node`` moves the start-up's objects out of the garbage collector's way before it spins.

A full collection of the planner's start-up objects (modules, node, World) took about 100 ms, a
tick gap of five periods at 50 Hz (docs/reliability.md, the soak); ``gc.freeze`` after the
construction takes them out of every later collection.
"""

import gc

from chase_planner.ros import entry
from chase_planner.ros.spin import spin_node
import rclpy
from rclpy.node import Node


def test_spin_node_freezes_the_start_up_objects_before_spinning():
    seen = {}

    def make_node() -> Node:
        node = Node('spin_memory_probe')

        def on_timer() -> None:
            # spinning: the node built at start-up is no longer in a collected generation
            if 'frozen' not in seen:
                seen['frozen'] = gc.get_freeze_count()
                seen['node_collected'] = any(o is node for o in gc.get_objects())
                rclpy.try_shutdown()
        node.create_timer(0.01, on_timer)
        return node

    gc.unfreeze()
    try:
        assert spin_node(make_node, 'spin_memory_probe', args=[]) == 0
    finally:
        gc.unfreeze()
        entry.uninstall()
    assert seen['frozen'] > 0
    assert not seen['node_collected']
