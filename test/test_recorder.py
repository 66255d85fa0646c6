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

"""The recorder node in-process: a round trip through a bag, and its refusals."""

import os

# In-process tests: all nodes share one Context, no discovery beyond this process.
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'OFF')


from chase_planner.errors import UsageError  # noqa: E402
from chase_planner.io.bag import bag_topics, BagError, read_messages  # noqa: E402
from chase_planner.ros.qos import TOPIC_QOS  # noqa: E402
from chase_planner.ros.recorder_node import KNOWN_TOPICS, RecorderNode  # noqa: E402
from chase_planner.ros.recorder_node import subscription_qos  # noqa: E402
from geometry_msgs.msg import Point32, PolygonInstanceStamped, PoseStamped  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
import pytest  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from ros_helpers import spin_until  # noqa: E402
from std_msgs.msg import String  # noqa: E402

LATCHED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def _polygon(i: int) -> PolygonInstanceStamped:
    m = PolygonInstanceStamped()
    m.header.frame_id = 'map'
    m.polygon.id = i
    m.polygon.polygon.points = [Point32(x=float(i), y=0.0), Point32(x=i + 1.0, y=0.0),
                                Point32(x=i + 1.0, y=1.0)]
    return m


def _pose(i: int) -> PoseStamped:
    m = PoseStamped()
    m.header.frame_id = 'map'
    m.header.stamp.sec = i
    m.pose.position.x = float(i)
    m.pose.position.y = -float(i)
    m.pose.orientation.w = 1.0
    return m


def test_round_trip(context, tmp_path):
    """Every message published is in the bag in order, with type, QoS and type hash."""
    out = tmp_path / 'run'
    pub_node = rclpy.create_node('publisher', namespace='/robot', context=context)
    # Latched topics published *before* the recorder exists: their history must be kept.
    obstacles = pub_node.create_publisher(PolygonInstanceStamped, 'obstacles', LATCHED)
    status = pub_node.create_publisher(String, 'chase/status', LATCHED)
    sent_obstacles = [_polygon(i) for i in range(5)]
    for m in sent_obstacles:
        obstacles.publish(m)
    status.publish(String(data='IDLE'))

    rec = RecorderNode(namespace='/robot', context=context,
                       parameter_overrides=[Parameter('output', value=str(out))])
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(rec)
    ex.add_node(pub_node)
    target = pub_node.create_publisher(PoseStamped, 'target/pose', RELIABLE)
    cmd = pub_node.create_publisher(PoseStamped, 'chaser/cmd_pose', RELIABLE)
    # the body's topics (docs/design.md section 18.5)
    vel = pub_node.create_publisher(TwistStamped, 'cmd_vel', RELIABLE)
    odom = pub_node.create_publisher(Odometry, 'odom', RELIABLE)
    assert spin_until(ex, lambda: target.get_subscription_count() == 1
                      and cmd.get_subscription_count() == 1
                      and vel.get_subscription_count() == 1
                      and odom.get_subscription_count() == 1
                      and rec.counts['/robot/obstacles'] == 5
                      and rec.counts['/robot/chase/status'] == 1)
    sent_target = [_pose(i) for i in range(200)]
    sent_cmd = [_pose(1000 + i) for i in range(50)]
    sent_vel = [TwistStamped() for _ in range(10)]
    sent_odom = [Odometry() for _ in range(10)]
    # frame names whose CDR ends 8-byte aligned: no padding bytes, which are not zeroed
    for i, (v, o) in enumerate(zip(sent_vel, sent_odom)):
        v.header.frame_id = 'b_l'
        v.twist.linear.x, v.twist.angular.z = 0.1 * i, -0.05 * i
        o.header.frame_id, o.child_frame_id = 'odom_00', 'base_00'
        o.pose.pose.position.x = float(i)
    for i, m in enumerate(sent_target):
        target.publish(m)
        if i % 4 == 0:
            cmd.publish(sent_cmd[i // 4])
        if i % 20 == 0:
            vel.publish(sent_vel[i // 20])
            odom.publish(sent_odom[i // 20])
        ex.spin_once(timeout_sec=0)
    status.publish(String(data='CHASING'))
    assert spin_until(ex, lambda: rec.counts['/robot/target/pose'] == 200
                      and rec.counts['/robot/chaser/cmd_pose'] == 50
                      and rec.counts['/robot/cmd_vel'] == 10 and rec.counts['/robot/odom'] == 10
                      and rec.counts['/robot/chase/status'] == 2)
    hashes = {t: str(pub_node.get_publishers_info_by_topic(t)[0].topic_type_hash)
              for t in ('/robot/target/pose', '/robot/obstacles', '/robot/chase/status')}
    rec.destroy_node()
    pub_node.destroy_node()

    expected = {
        '/robot/obstacles': [serialize_message(m) for m in sent_obstacles],
        '/robot/chase/status': [serialize_message(String(data=w)) for w in ('IDLE', 'CHASING')],
        '/robot/target/pose': [serialize_message(m) for m in sent_target],
        '/robot/chaser/cmd_pose': [serialize_message(m) for m in sent_cmd],
        '/robot/cmd_vel': [serialize_message(m) for m in sent_vel],
        '/robot/odom': [serialize_message(m) for m in sent_odom],
    }
    # rosbags' Reader: bytes as sent, in order per topic, type and type hash
    got = {}
    for m in read_messages(out):
        got.setdefault(m.topic, []).append(m.data)
    assert got == expected
    conns = bag_topics(out)
    assert conns['/robot/target/pose'].msgtype == 'geometry_msgs/msg/PoseStamped'
    assert conns['/robot/obstacles'].msgtype == 'geometry_msgs/msg/PolygonInstanceStamped'
    assert conns['/robot/cmd_vel'].msgtype == 'geometry_msgs/msg/TwistStamped'
    assert conns['/robot/odom'].msgtype == 'nav_msgs/msg/Odometry'
    for topic, digest in hashes.items():
        assert conns[topic].digest == digest
    qos = {t: c.ext.offered_qos_profiles for t, c in conns.items()}
    assert [q.durability.name for q in qos['/robot/obstacles']] == ['TRANSIENT_LOCAL']
    assert [q.reliability.name for q in qos['/robot/chase/status']] == ['RELIABLE']
    assert [q.durability.name for q in qos['/robot/target/pose']] == ['VOLATILE']
    assert [m.decode().pose.position.x for m in read_messages(out, ['/robot/target/pose'])] \
        == [float(i) for i in range(200)]

    # the mcap library's reader (what Foxglove uses) reads the same bytes and metadata
    mcap_got = {}
    with open(out / 'run.mcap', 'rb') as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema.encoding == 'ros2msg'
            assert channel.message_encoding == 'cdr'
            assert 'offered_qos_profiles' in channel.metadata
            assert channel.metadata['topic_type_hash'] == conns[channel.topic].digest
            mcap_got.setdefault(channel.topic, []).append(bytes(message.data))
        assert reader.get_header().profile == 'ros2'
    assert mcap_got == expected


def test_default_topics_are_the_fixed_topics():
    assert set(KNOWN_TOPICS) == {
        'target/pose', 'obstacles', 'chaser/pose', 'chaser/cmd_pose', 'chaser/path',
        'chase/status', 'diagnostics', 'chase/markers', 'chase/params',
        'chase/obstacle_markers', 'chase/distance',
        'target/fix', 'chaser/fix', 'chaser/cmd_fix', 'map/datum',
        'target/estimate', 'target/predicted', 'cmd_vel', 'odom', 'scan', 'chase/local_grid'}
    assert KNOWN_TOPICS['cmd_vel'] == 'geometry_msgs/msg/TwistStamped'
    assert KNOWN_TOPICS['odom'] == 'nav_msgs/msg/Odometry'
    # a robot's odometry may be published best effort
    assert subscription_qos('odom').reliability == ReliabilityPolicy.BEST_EFFORT
    assert subscription_qos('cmd_vel').reliability == ReliabilityPolicy.RELIABLE
    assert {t for t in KNOWN_TOPICS if KNOWN_TOPICS[t] == 'sensor_msgs/msg/NavSatFix'} == {
        'target/fix', 'chaser/fix', 'chaser/cmd_fix', 'map/datum'}
    # map/datum is latched like chase/params: a recorder started late still gets the datum
    for latched in ('chase/params', 'map/datum'):
        q = subscription_qos(latched)
        assert q.durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert q.reliability == ReliabilityPolicy.RELIABLE
    assert TOPIC_QOS['map/datum'].durability == DurabilityPolicy.TRANSIENT_LOCAL
    # a GPS receiver on the robot may publish best effort
    assert subscription_qos('chaser/fix').reliability == ReliabilityPolicy.BEST_EFFORT
    assert {'target/fix', 'chaser/fix', 'chaser/cmd_fix'} <= set(TOPIC_QOS)
    # a scanner's driver publishes sensor data (best effort); the grid is latched
    assert KNOWN_TOPICS['scan'] == 'sensor_msgs/msg/LaserScan'
    assert subscription_qos('scan').reliability == ReliabilityPolicy.BEST_EFFORT
    assert KNOWN_TOPICS['chase/local_grid'] == 'nav_msgs/msg/OccupancyGrid'
    assert subscription_qos('chase/local_grid').durability == DurabilityPolicy.TRANSIENT_LOCAL


def test_existing_output_is_refused(context, tmp_path):
    out = tmp_path / 'taken'
    out.mkdir()
    (out / 'keep.txt').write_text('mine')
    with pytest.raises(BagError, match='exists already'):
        RecorderNode(context=context, parameter_overrides=[Parameter('output', value=str(out))])
    assert sorted(p.name for p in out.iterdir()) == ['keep.txt']
    assert (out / 'keep.txt').read_text() == 'mine'


def test_bad_parameters_fail_at_start(context, tmp_path):
    with pytest.raises(UsageError, match='topics'):
        RecorderNode(context=context, parameter_overrides=[
            Parameter('output', value=str(tmp_path / 'a')),
            Parameter('topics', value=['ok', 'not a topic!'])])
    assert not (tmp_path / 'a').exists()


def test_other_topic_recorded_once_published(context, tmp_path):
    """A topic not in docs/design.md section 5.2 is subscribed when a publisher appears."""
    out = tmp_path / 'extra'
    rec = RecorderNode(context=context, parameter_overrides=[
        Parameter('output', value=str(out)), Parameter('topics', value=['extra/words'])])
    pub_node = rclpy.create_node('publisher', context=context)
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(rec)
    ex.add_node(pub_node)
    pub = pub_node.create_publisher(String, 'extra/words', RELIABLE)
    assert spin_until(ex, lambda: pub.get_subscription_count() == 1)
    for w in ('a', 'b', 'c'):
        pub.publish(String(data=w))
    assert spin_until(ex, lambda: rec.message_count == 3)
    rec.destroy_node()
    pub_node.destroy_node()
    msgs = list(read_messages(out))
    assert [(m.topic, m.msgtype, m.decode().data) for m in msgs] == [
        ('/extra/words', 'std_msgs/msg/String', w) for w in 'abc']


def test_params_topic_is_latched_and_recorded(context, tmp_path):
    """make_params_publisher: a recorder started later still gets the parameters as JSON."""
    import dataclasses
    import json

    from chase_planner.ros.params_topic import make_params_publisher

    @dataclasses.dataclass(frozen=True)
    class Params:
        method: str = 'shortest_leap'
        tick_rate: float = 10.0
        bounds: tuple = (0.0, 1.0)

    node = rclpy.create_node('planner', namespace='/r2', context=context)
    republish = make_params_publisher(node, Params())
    out = tmp_path / 'params'
    rec = RecorderNode(namespace='/r2', context=context,
                       parameter_overrides=[Parameter('output', value=str(out))])
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(rec)
    ex.add_node(node)
    assert spin_until(ex, lambda: rec.counts['/r2/chase/params'] == 1)
    republish(Params(tick_rate=20.0))
    assert spin_until(ex, lambda: rec.counts['/r2/chase/params'] == 2)
    rec.destroy_node()
    node.destroy_node()
    values = [json.loads(m.decode().data) for m in read_messages(out)]
    first = {'node': '/r2/planner', 'method': 'shortest_leap', 'tick_rate': 10.0,
             'bounds': [0.0, 1.0]}
    assert values == [first, dict(first, tick_rate=20.0)]
    conn = bag_topics(out)['/r2/chase/params']
    assert [q.durability.name for q in conn.ext.offered_qos_profiles] == ['TRANSIENT_LOCAL']
