"""Fixtures of the mission tests: a three-zone site, the fakes of mission_manager.mock, our two nodes.

The nodes are started with this interpreter (the workspace .venv) on their `nodes/` executables: the catkin
relays in devel/lib use /usr/bin/python3, which lacks numpy and OpenCV on this machine.
"""
import json
import pathlib
import sqlite3
import sys

import pytest

from mission_manager.mock import write_site
from tests.harness.plugin import wait_for

ROOT = pathlib.Path(__file__).resolve().parents[3]
MISSION_MANAGER = [sys.executable, str(ROOT / "src/mission_manager/nodes/mission_manager")]
TASK_MANAGER = [sys.executable, str(ROOT / "src/task_manager/nodes/task_manager")]
FAKE = [sys.executable, "-m", "mission_manager.mock"]


class Stack:
    def __init__(self, rospy, spawn, tmp_path):
        self.rospy, self.spawn, self.tmp = rospy, spawn, tmp_path
        self.db_path = tmp_path / "tasks.sqlite"
        self.bag_dir = tmp_path / "bags"
        self.procs = {}

    def site(self, mapped=True):
        self.site_dir = write_site(tmp_path_site(self.tmp), mapped=mapped)
        return self.site_dir

    def fake_nav(self, waypoint_s=0.05, cross_s=0.3, skip_every=0, *extra):
        self.procs["fake_nav"] = self.spawn([*FAKE, "nav_stack", f"_waypoint_s:={waypoint_s}", f"_cross_s:={cross_s}",
                                             f"_skip_every:={skip_every}", *extra], name="fake_nav")
        self.rospy.wait_for_service("fake_nav/events", timeout=30)

    def mission_manager(self, *extra):
        self.procs["mission_manager"] = self.spawn([*MISSION_MANAGER, f"_site_dir:={self.site_dir}", "_settle_s:=0.1",
                                                    *extra], name="mission_manager")
        self.rospy.wait_for_service("detect_zone", timeout=30)
        wait_for(lambda: _subscribes("/mission_manager", "/odom"), 30, what="mission_manager subscribed to /odom")

    def simulated_recognition(self, sim_args):
        """What a recognition in the simulator needs: sim.launch (nav:=none in `sim_args`), the mapping stand-ins,
        goal_profiler and the mission manager saving maps with the stand-in map_saver. Returns the mapping launch,
        which a test stops before it starts navigation."""
        sim = self.spawn(["roslaunch", "advanrobot_sim", "sim.launch", *sim_args], name="sim_demo_store")
        wait_for(lambda: self.rospy.has_param("/use_sim_time") or not sim.running(), 60, what="sim.launch up")
        mapping = self.spawn(["roslaunch", "advanrobot_sim", "mapping.launch"], name="mapping")
        self.spawn(["rosrun", "goal_profiler", "goal_profiler", "_sample_rate_hz:=5.0"], name="goal_profiler")
        self.mission_manager("_map_saver_cmd:=rosrun advanrobot_sim map_saver -f", "_recognition_poll_s:=0.5",
                             "_settle_s:=1.0")
        self.rospy.wait_for_service("/goal_profiler/recording", timeout=60)
        return mapping

    def drive(self, route, name, timeout_s=240):
        """The scripted operator along `route` (world-frame steps, tests.integration.waypoints.scripted_operator);
        the test fails when it does not finish the route."""
        proc = self.spawn([sys.executable, "-m", "tests.integration.waypoints.scripted_operator", f"_route:={route!r}",
                           "_step_timeout_s:=200.0"], name=name)
        wait_for(lambda: not proc.running(), timeout_s, what=f"{name} drive")
        assert proc.returncode() == 0, f"{name} failed:\n{proc.log_tail(20)}"

    def task_manager(self, name="task_manager", *extra, wait=True):
        proc = self.spawn([*TASK_MANAGER, f"_db_path:={self.db_path}", f"_bag_dir:={self.bag_dir}", "_sim:=true",
                           "_low_battery_fraction:=0.2", *extra], name=name)
        self.procs[name] = proc
        if wait:
            task_client(self.rospy)  # the database schema exists once the action server is up
        return proc

    def events(self):
        from std_srvs.srv import Trigger

        return json.loads(self.rospy.ServiceProxy("fake_nav/events", Trigger)().message)

    def query(self, sql, *args):
        with sqlite3.connect(self.db_path) as db:
            db.row_factory = sqlite3.Row
            return [dict(r) for r in db.execute(sql, args)]


def _subscribes(node, topic):
    """True once the master lists `node` among the subscribers of `topic` (its odometer counts from then)."""
    import rosgraph

    _pubs, subs, _srvs = rosgraph.Master("/harness").getSystemState()
    return any(t == topic and node in nodes for t, nodes in subs)


def tmp_path_site(tmp):
    path = tmp / "site"
    path.mkdir(exist_ok=True)
    return path


@pytest.fixture
def stack(ros_client, spawn, tmp_path):
    return Stack(ros_client, spawn, tmp_path)


def task_client(rospy):
    import actionlib

    from advanrobot_msgs.msg import TaskAction

    client = actionlib.SimpleActionClient("task_manager", TaskAction)
    assert client.wait_for_server(rospy.Duration(30)), "task_manager action server did not come up"
    return client


__all__ = ["wait_for"]
