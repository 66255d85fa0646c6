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

"""Bag surgery for the replay tests: copy a recorded bag as another recording would be."""

import json
from pathlib import Path
from typing import Callable, List, Optional, Tuple

from chase_planner.io.bag import bag_topics, BagWriter, read_messages, typestore
from chase_planner.io.run import load_run
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__String as String

#: edit(topic, log time, decoded message) -> (log time, message) to write, or None to drop it
Edit = Callable[[str, int, object], Optional[Tuple[int, object]]]


def rewrite_bag(src: Path, dst: Path, edit: Edit) -> None:
    """
    Copy a bag, passing each message through ``edit``.

    ``edit(topic, log_ns, msg)`` returns the (log time, message) to write, or None to drop it;
    the messages are written in their new log-time order.
    """
    conns = bag_topics(src)
    w = BagWriter(dst)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    kept = []
    for m in read_messages(src):
        edited = edit(m.topic, m.timestamp, m.decode())
        if edited is not None:
            kept.append((edited[0], m.topic, edited[1]))
    for log_ns, topic, msg in sorted(kept, key=lambda k: k[0]):
        w.write(out[topic], log_ns, bytes(typestore().serialize_cdr(msg, conns[topic].msgtype)))
    w.close()


def stamp_ns(msg) -> int:
    """Return the header stamp of a message, ns."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def with_params(msg, changes: dict):
    """Return a chase/params message with some parameters changed."""
    return String(data=json.dumps(dict(json.loads(msg.data), **changes)))


def moves(run) -> List[int]:
    """Return the ticks (1-based) whose command moved the chaser."""
    return [k for k in range(2, len(run.cmd) + 1)
            if run.cmd[k - 1].value != run.cmd[k - 2].value]


def moves_without_target(run) -> List[int]:
    """Return the ticks that moved the chaser while no target pose stamped before is recorded."""
    first = run.targets[0].stamp_ns if run.targets else None
    return [k for k in moves(run) if first is None or run.cmd[k - 1].stamp_ns < first]


def target_matched_late(src: Path, dst: Path, ticks: int, **changes) -> List[int]:
    """
    Copy a bag as a recorder whose target/pose subscription matched late would have written it.

    The target poses stamped up to the ``ticks``-th move of the chaser are left out (optionally
    the planner parameters are changed too); return the ticks that moved the chaser with no
    target pose in the copy yet (the ``ticks`` moves, and the next when no pose is stamped
    before it).
    """
    moved = moves(load_run(src))
    cut = load_run(src).cmd[moved[ticks - 1] - 1].stamp_ns

    def edit(topic, log_ns, msg):
        if topic.endswith('target/pose'):
            return None if stamp_ns(msg) <= cut else (log_ns, msg)
        if topic.endswith('chase/params') and changes:
            msg = with_params(msg, changes)
        return log_ns, msg
    rewrite_bag(src, dst, edit)
    blind = moves_without_target(load_run(dst))
    assert blind[:ticks] == moved[:ticks] and len(blind) <= ticks + 1, (blind, moved)
    return blind
