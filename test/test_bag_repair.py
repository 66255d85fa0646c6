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

"""Bag writing, flushing and ``chase bag-repair`` without ROS: truncated files at any offset."""

from chase_planner import cli
from chase_planner.io.bag import bag_topics, BagError, BagWriter, make_qos, read_messages
from chase_planner.io.bag import repair_bag, typestore
from hypothesis import given, settings, strategies as st
import pytest
from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__String as String

LATCHED = make_qos('reliable', 'transient_local', depth=1)


def _cdr(text: str) -> bytes:
    return bytes(typestore().serialize_cdr(String(data=text), 'std_msgs/msg/String'))


def _killed_bag(path, flushed: int, unflushed: int) -> int:
    """Write a bag as a killed recorder leaves it; return the size of the flushed part."""
    w = BagWriter(path)
    a = w.add_topic('/a', 'std_msgs/msg/String', [LATCHED])
    b = w.add_topic('/b', 'std_msgs/msg/String')
    for i in range(flushed):
        w.write(a if i % 3 else b, 1000 + i, _cdr(str(i)))
        if i % 7 == 6:
            w.flush()
    w.flush()
    size = w.mcap_path.stat().st_size
    for i in range(flushed, flushed + unflushed):
        w.write(a, 1000 + i, _cdr(str(i)))
    w.flush()  # even these reach the file, but the kill comes before close()
    return size


def test_writer_refuses_existing_directory(tmp_path):
    with pytest.raises(BagError, match='exists already'):
        BagWriter(tmp_path)


def test_repair_in_place_keeps_topics_qos_and_damaged_file(tmp_path, capsys):
    bag = tmp_path / 'run'
    _killed_bag(bag, 20, 0)
    with pytest.raises(BagError, match='bag-repair'):
        list(read_messages(bag))
    assert cli.main(['bag-repair', str(bag)]) == 0
    assert '20 messages on 2 topics' in capsys.readouterr().out
    assert [m.decode().data for m in read_messages(bag)] == [str(i) for i in range(20)]
    conns = bag_topics(bag)
    assert conns['/a'].ext.offered_qos_profiles == [LATCHED]
    assert conns['/a'].digest == typestore().hash_rihs01('std_msgs/msg/String')
    assert (bag / 'run.mcap.damaged').is_file()
    # a valid bag is left alone
    assert cli.main(['bag-repair', str(bag)]) == 0
    assert 'already a valid bag' in capsys.readouterr().out


@settings(max_examples=30, deadline=None)
@given(flushed=st.integers(1, 40), cut=st.floats(0.0, 1.0))
def test_truncated_anywhere_after_flush_recovers_flushed_prefix(tmp_path_factory, flushed, cut):
    bag = tmp_path_factory.mktemp('t') / 'run'
    size = _killed_bag(bag, flushed, 15)
    mcap = bag / 'run.mcap'
    full = mcap.stat().st_size
    keep = size + int(cut * (full - size))  # a kill while the tail was being written
    with open(mcap, 'r+b') as f:
        f.truncate(keep)
    out = bag.parent / 'fixed'
    report = repair_bag(bag, out)
    got = [int(m.decode().data) for m in read_messages(out)]
    assert got == list(range(len(got)))
    assert flushed <= len(got) <= flushed + 15
    assert report.messages == len(got)


def test_repair_refuses_existing_output_and_non_bags(tmp_path, capsys):
    bag = tmp_path / 'run'
    _killed_bag(bag, 3, 0)
    (tmp_path / 'taken').mkdir()
    assert cli.main(['bag-repair', str(bag), '-o', str(tmp_path / 'taken')]) == 2
    assert 'exists already' in capsys.readouterr().err
    junk = tmp_path / 'junk'
    junk.mkdir()
    (junk / 'junk.mcap').write_bytes(b'not an mcap file at all')
    assert cli.main(['bag-repair', str(junk)]) == 2
    assert 'not an MCAP file' in capsys.readouterr().err
    assert cli.main(['bag-repair', str(tmp_path / 'missing')]) == 2


def test_killed_before_first_flush_repairs_to_an_empty_bag(tmp_path):
    bag = tmp_path / 'early'
    w = BagWriter(bag)
    w.add_topic('/a', 'std_msgs/msg/String')
    w.write(w.add_topic('/a', 'std_msgs/msg/String'), 1, _cdr('lost'))  # never flushed
    report = repair_bag(bag)
    assert report.messages == 0
    assert list(read_messages(bag)) == []
