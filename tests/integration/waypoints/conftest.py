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
    """DispatchWaypointsGoal for [(x, y), ...] facing along +x, or [(x, y, yaw), ...] facing yaw [rad]."""
    from geometry_msgs.msg import PoseStamped

    from advanrobot_msgs.msg import DispatchWaypointsGoal
    from goal_dispatcher.conversions import quaternion_from_yaw

    waypoints = []
    for point in points:
        x, y, yaw = (*point, 0.0)[:3]
        p = PoseStamped()
        p.header.frame_id = frame_id
        p.pose.position.x, p.pose.position.y = float(x), float(y)
        p.pose.orientation = quaternion_from_yaw(yaw)
        waypoints.append(p)
    return DispatchWaypointsGoal(waypoints=waypoints, zone=zone)


def nav_state(state):
    from advanrobot_msgs.msg import NavControlState

    return NavControlState(state=state, reason="scripted by test")


def near(a, b, tol=1e-3):
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= tol


class ScriptedPose:
    """Broadcasts tf map→base_footprint at `rate_hz` from a pose script (wall time in this process).

    `pose_at(t)` maps seconds since `go()` to (x, y, yaw); before `go()` the first pose is held,
    and nothing is sent until `start()`.
    """

    def __init__(self, pose_at, rate_hz=50.0):
        self._pose_at = pose_at
        self._period = 1.0 / rate_hz
        self._stop = threading.Event()
        self._t0 = None
        self._thread = None

    def start(self):
        import tf2_ros

        self._broadcaster = tf2_ros.TransformBroadcaster()
        self._thread = threading.Thread(target=self._run, name="scripted-pose", daemon=True)
        self._thread.start()
        return self

    def go(self):
        import time

        self._t0 = time.monotonic()

    def _run(self):
        import time

        import rospy
        from geometry_msgs.msg import TransformStamped

        while not self._stop.is_set():
            t = 0.0 if self._t0 is None else time.monotonic() - self._t0
            x, y, yaw = self._pose_at(t)
            msg = TransformStamped()
            msg.header.stamp = rospy.Time.now()
            msg.header.frame_id, msg.child_frame_id = "map", "base_footprint"
            msg.transform.translation.x, msg.transform.translation.y = x, y
            msg.transform.rotation.z, msg.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            self._broadcaster.sendTransform(msg)
            self._stop.wait(self._period)

    def stop(self):
        self._stop.set()
        if self._thread:
            self._thread.join(2.0)


def l_route(speed_mps=2.0, leg1=4.0, leg2=3.0):
    """Pose script: along +x for leg1 metres, turn left in place, along +y for leg2 metres, then stand still."""
    def pose_at(t):
        s = t * speed_mps
        if s <= leg1:
            return s, 0.0, 0.0
        s -= leg1
        return leg1, min(s, leg2), math.pi / 2
    return pose_at


class PathWatcher:
    """Latest goal_profiler/waypoints and goal_profiler/markers messages."""

    def __init__(self, rospy):
        from nav_msgs.msg import Path
        from visualization_msgs.msg import MarkerArray

        self.path = None
        self.markers = None
        self._subs = [rospy.Subscriber("/goal_profiler/waypoints", Path, self._on_path, queue_size=10),
                      rospy.Subscriber("/goal_profiler/markers", MarkerArray, self._on_markers, queue_size=10)]

    def _on_path(self, msg):
        self.path = msg

    def _on_markers(self, msg):
        self.markers = msg

    def close(self):
        for s in self._subs:
            s.unregister()
