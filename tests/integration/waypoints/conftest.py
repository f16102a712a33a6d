"""Shared helpers of the waypoint integration tests (goal_dispatcher with its fake move_base, goal_profiler)."""
import json
import math
import threading

import pytest


class MockLog:
    """Latest event log of a spawned fake_move_base (JSON on the latched topic /fake_move_base/log)."""

    def __init__(self, rospy):
        from std_msgs.msg import String

        self._lock = threading.Lock()
        self._events = []
        self._sub = rospy.Subscriber("/fake_move_base/log", String, self._on_log, queue_size=10)

    def _on_log(self, msg):
        with self._lock:
            self._events = json.loads(msg.data)

    @property
    def events(self):
        with self._lock:
            return list(self._events)

    def of(self, kind):
        return [e for e in self.events if e["event"] == kind]

    def goals(self):
        return [(round(e["x"], 3), round(e["y"], 3)) for e in self.of("goal")]

    def close(self):
        self._sub.unregister()


@pytest.fixture
def mock_log(ros_client):
    log = MockLog(ros_client)
    yield log
    log.close()


def dispatch_goal(points, zone="zone_test", frame_id="map"):
    """DispatchWaypointsGoal for [(x, y), ...] facing along +x."""
    from geometry_msgs.msg import PoseStamped

    from advanrobot_msgs.msg import DispatchWaypointsGoal

    waypoints = []
    for x, y in points:
        p = PoseStamped()
        p.header.frame_id = frame_id
        p.pose.position.x, p.pose.position.y = float(x), float(y)
        p.pose.orientation.w = 1.0
        waypoints.append(p)
    return DispatchWaypointsGoal(waypoints=waypoints, zone=zone)


def nav_state(state):
    from advanrobot_msgs.msg import NavControlState

    return NavControlState(state=state, reason="scripted by test")


def near(a, b, tol=1e-3):
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= tol
