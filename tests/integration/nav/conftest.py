"""Fixtures of the navigation stand-in tests: a kinematic fake simulator and the stand-ins on a private master.

`nav_stack(mode)` starts `advanrobot_sim.mock` (which publishes /clock at rtf 5, /odom, tf, /scan and
/sim/ground_truth of the rack_room world) and the stand-ins of that mode; everything is stopped when
the test ends. The test process itself stays on wall time (harness `ros_client`).
"""
import contextlib
import math
import sys
import threading

import pytest

from tests.harness.plugin import wait_for

RTF = 5.0


class GroundTruth:
    """Latest /sim/ground_truth pose (x, y, yaw) and speed, plus the sim time it was stamped with."""

    def __init__(self, rospy):
        from nav_msgs.msg import Odometry

        self._lock = threading.Lock()
        self.pose = None
        self.speed = None
        self.stamp_s = None
        self._sub = rospy.Subscriber("/sim/ground_truth", Odometry, self._on, queue_size=5)

    def _on(self, msg):
        q = msg.pose.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        with self._lock:
            self.pose = (msg.pose.pose.position.x, msg.pose.pose.position.y, yaw)
            self.speed = (msg.twist.twist.linear.x, msg.twist.twist.angular.z)
            self.stamp_s = msg.header.stamp.to_sec()

    def settled(self, sim_s=1.0, timeout_s=20.0):
        """The pose once `sim_s` more seconds of sim time have been seen (this process may lag the simulator)."""
        start = self.stamp_s
        wait_for(lambda: self.stamp_s >= start + sim_s, timeout_s, what=f"{sim_s} s more of /sim/ground_truth")
        return self.pose

    def close(self):
        self._sub.unregister()


@pytest.fixture
def rack_room_map(tmp_path):
    from advanrobot_sim.map_io import map_from_world, save_map
    from advanrobot_sim.mock import rack_room_world

    return save_map(map_from_world(rack_room_world()), str(tmp_path / "rack_room"))


def _load_standin_params(ros_client):
    """config/nav_standins.yaml onto the parameter server, each top-level key a node's private namespace."""
    import rospkg
    import yaml

    path = rospkg.RosPack().get_path("advanrobot_sim") + "/config/nav_standins.yaml"
    with open(path) as f:
        for node, params in yaml.safe_load(f).items():
            ros_client.set_param("/" + node, params)


@pytest.fixture
def nav_stack(ros_client, spawn, rack_room_map):
    started = {}
    truth = []

    def _start(mode="amcl", start=(1.0, 2.2, 0.0), move_base_args=(), amcl_args=()):
        ros_client.set_param("/use_sim_time", True)
        started["sim"] = spawn([sys.executable, "-m", "advanrobot_sim.mock", "_world:=rack_room", f"_rtf:={RTF}",
                                f"_start:=[{start[0]}, {start[1]}, {start[2]}]", "__name:=sim"], name="mock_sim")
        # the stand-ins' shipped parameters, as sim.launch loads them (config/nav_standins.yaml: the field's planner,
        # footprint and amcl values): with GlobalPlanner's defaults (the gradient path on A* potentials) the
        # stand-in fails to plan where the real planner fails too; the command line below overrides a few
        _load_standin_params(ros_client)
        common = ["_controller_frequency:=10.0", "_planner_patience:=3.0", *move_base_args]
        if mode == "amcl":
            started["map_server"] = spawn(["rosrun", "advanrobot_sim", "map_server", rack_room_map], name="map_server")
            started["amcl"] = spawn(["rosrun", "advanrobot_sim", "amcl", *amcl_args], name="amcl")
        else:
            started["slam"] = spawn(["rosrun", "advanrobot_sim", "slam_gmapping", "_map_update_interval:=1.0",
                                     "_xmin:=-1.0", "_ymin:=-1.0", "_xmax:=9.0", "_ymax:=6.0"], name="slam_gmapping")
        started["move_base"] = spawn(["rosrun", "advanrobot_sim", "move_base", *common], name="move_base")
        gt = GroundTruth(ros_client)
        truth.append(gt)
        wait_for(lambda: gt.pose is not None, 30, what=f"/sim/ground_truth from the fake simulator\n"
                                                         f"{started['sim'].log_tail()}")
        return gt, started

    yield _start
    for gt in truth:
        gt.close()
    with contextlib.suppress(KeyError):
        ros_client.delete_param("/use_sim_time")


def move_base_client(ros_client, started):
    import actionlib
    from move_base_msgs.msg import MoveBaseAction

    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    assert client.wait_for_server(ros_client.Duration(30)), \
        f"move_base stand-in did not come up:\n{started['move_base'].log_tail()}"
    return client


def goal(x, y, yaw, frame="map"):
    from move_base_msgs.msg import MoveBaseGoal

    g = MoveBaseGoal()
    g.target_pose.header.frame_id = frame
    g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
    g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return g


@pytest.fixture
def nav_tools():
    """Helpers for the tests: `client(ros_client, started)` and `goal(x, y, yaw, frame)`."""
    import types

    return types.SimpleNamespace(client=move_base_client, goal=goal)
