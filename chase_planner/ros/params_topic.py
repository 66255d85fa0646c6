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
The latched ``chase/params`` topic: a node's effective parameters as JSON.

A bag that records it is self-describing: ``chase replay`` re-runs the core with exactly these
parameters. The message is a std_msgs/String holding one JSON object, the fields of the
parameter dataclass plus ``"node"`` (the node's fully qualified name); published reliable and
transient local (depth 1), once at start and again after every accepted change.
"""

import dataclasses
import json
import math
from typing import Any, Callable, Dict

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

#: relative topic name
TOPIC = 'chase/params'
#: reliable, transient local, depth 1: a late joiner (the recorder) gets the current values
PARAMS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


def params_json(node: Node, params: Any) -> str:
    """
    Return the JSON text of a parameter dataclass (tuples become lists, NaN null).

    NaN, an unset datum, has no JSON number: it is written null, which reads back as unset.

    :param node: the node whose parameters they are
    :param params: a dataclass instance
    """
    values: Dict[str, Any] = {'node': node.get_fully_qualified_name()}
    for f in dataclasses.fields(params):
        v = getattr(params, f.name)
        values[f.name] = (list(v) if isinstance(v, tuple)
                          else None if isinstance(v, float) and math.isnan(v) else v)
    return json.dumps(values, sort_keys=True, allow_nan=False)


def make_params_publisher(node: Node, params: Any) -> Callable[[Any], None]:
    """
    Publish ``params`` on the latched ``chase/params`` topic of ``node``.

    :param node: the node
    :param params: its parameter dataclass (published at once)
    :return: a function to call with the new dataclass after each accepted change
    """
    pub = node.create_publisher(String, TOPIC, PARAMS_QOS)

    def publish(new_params: Any) -> None:
        pub.publish(String(data=params_json(node, new_params)))

    publish(params)
    return publish
