"""robot.launch sim:=true really runs, and every frame of the URDF is on /tf_static from exactly one node.

The simulator publishes robot.yaml's frames; robot_state_publisher (in `second_camera/`) adds only the
second camera. A frame with two publishers, or a URDF frame with none, fails here.
"""
import os
import threading

import xacro

from tests.harness.plugin import wait_for

XACRO_FILE = os.path.join(os.path.dirname(__file__), "..", "urdf", "advanrobot.urdf.xacro")


class StaticFrames:
    """child frame -> set of the nodes (callerid) that published it on /tf_static."""

    def __init__(self, rospy):
        from tf2_msgs.msg import TFMessage

        self._lock = threading.Lock()
        self.publishers = {}
        self._sub = rospy.Subscriber("/tf_static", TFMessage, self._on, queue_size=20)

    def _on(self, msg):
        caller = msg._connection_header.get("callerid", "?")
        with self._lock:
            for tf in msg.transforms:
                self.publishers.setdefault(tf.child_frame_id, set()).add(caller)

    def snapshot(self):
        with self._lock:
            return {k: set(v) for k, v in self.publishers.items()}

    def close(self):
        self._sub.unregister()


def test_robot_launch_sim_publishes_each_urdf_frame_once(ros_client, spawn):
    doc = xacro.process_file(XACRO_FILE, mappings={})
    urdf_children = {j.getElementsByTagName("child")[0].getAttribute("link") for j in doc.getElementsByTagName("joint")}
    launch = spawn(["roslaunch", "advanrobot_bringup", "robot.launch", "sim:=true", "world:=library_aisle",
                    "rtf:=10", "camera_rate:=0", "readers:=reader_1"], name="robot_sim")
    frames = StaticFrames(ros_client)
    try:
        wait_for(lambda: urdf_children <= set(frames.snapshot()) or not launch.running(), 90,
                 what="every URDF frame on /tf_static")
        assert launch.running(), f"robot.launch exited:\n{launch.log_tail(60)}"
        published = frames.snapshot()
        assert set(published) == urdf_children, "static frames beyond the URDF's"
        twice = {frame: nodes for frame, nodes in published.items() if len(nodes) != 1}
        assert not twice, f"frames with more than one publisher: {twice}"
        assert published["camera_2_link"] == {"/second_camera/robot_state_publisher"}
        assert published["antenna_1_1"] == {"/simulator"}
    finally:
        frames.close()
