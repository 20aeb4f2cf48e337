"""config/pmf.rviz shows what a running node publishes: each display's
topic is one of the node's, with the type the display needs and a QoS the
node's writer can serve, and the fixed frame is the node's task frame."""
import os
import time

import rclpy
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# RViz display class → the message type it subscribes to.
DISPLAY_TYPES = {
    "rviz_default_plugins/MarkerArray": "visualization_msgs/msg/MarkerArray",
    "rviz_default_plugins/Pose": "geometry_msgs/msg/PoseStamped",
}


def test_every_display_topic_is_published_by_the_node_with_its_type(ros, pmf_node):
    with open(os.path.join(ROOT, "config", "pmf.rviz")) as f:
        cfg = yaml.safe_load(f)
    manager = cfg["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "world"  # the node's frame_id default
    wanted = {d["Topic"]["Value"]: d for d in manager["Displays"] if d["Class"] in DISPLAY_TYPES}
    assert set(wanted) == {"/subspace_markers", "/target_pose"}, wanted.keys()
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        seen = dict(ros.get_topic_names_and_types())
        if all(t in seen for t in wanted):
            break
        rclpy.spin_once(ros, timeout_sec=0.1)
    for topic, display in wanted.items():
        assert DISPLAY_TYPES[display["Class"]] in seen.get(topic, []), (topic, seen.get(topic), pmf_node.output())
        # A reliable reader needs a reliable writer: the node's target_pose
        # is best effort (sensor data), its markers reliable.
        infos = ros.get_publishers_info_by_topic(topic)
        assert infos, topic
        writer_reliable = infos[0].qos_profile.reliability == rclpy.qos.ReliabilityPolicy.RELIABLE
        reader_reliable = display["Topic"]["Reliability Policy"] == "Reliable"
        assert writer_reliable or not reader_reliable, (topic, infos[0].qos_profile)


def test_the_tf_display_reads_the_nodes_tf_broadcast(ros, pmf_node):
    """RViz's TF display reads /tf (tf2_msgs/TFMessage, reliable): the node
    broadcasts the target there as frame pmf_target."""
    from tf2_msgs.msg import TFMessage

    with open(os.path.join(ROOT, "config", "pmf.rviz")) as f:
        displays = yaml.safe_load(f)["Visualization Manager"]["Displays"]
    assert any(d["Class"] == "rviz_default_plugins/TF" and d["Enabled"] for d in displays)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and not ros.get_publishers_info_by_topic("/tf"):
        rclpy.spin_once(ros, timeout_sec=0.1)
    infos = ros.get_publishers_info_by_topic("/tf")
    assert infos and infos[0].topic_type == "tf2_msgs/msg/TFMessage", infos
    assert infos[0].qos_profile.reliability == rclpy.qos.ReliabilityPolicy.RELIABLE
