"""A reusable fake move_base for tests: a MoveBaseAction server that drives a fake pose in a straight line.

This is a test stand-in (like py_trees_ros' `mock/` servers), not a navigation stack: it has no map,
no planner and no obstacles. It moves the robot pose towards each goal at a fixed pace, publishes
that pose as tf map→base_footprint, and records every goal, cancel and result so tests can check
what a client sent. Goals near an "unreachable" point never finish (the robot stays put until the
goal is cancelled); goals near an "abort" point end ABORTED after `abort_after_s`.

Use it in-process (`FakeMoveBase(FakeMoveBaseConfig(...)).start()`, rospy already initialised), or
as the node `rosrun goal_dispatcher fake_move_base _seconds_per_metre:=1.0 _unreachable:="[[3, 2]]"`,
whose event log is published as JSON on the latched topic `fake_move_base/log` (std_msgs/String).
"""
import dataclasses
import json
import math
import sys
import threading
from dataclasses import dataclass, field

import actionlib
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalID
from geometry_msgs.msg import TransformStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseResult
from std_msgs.msg import String

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin, stop_action_status_at_shutdown
from advanrobot_common.subscriptions import SubscriptionRepair
from goal_dispatcher.conversions import quaternion_from_yaw, yaw_from_quaternion


@dataclass
class FakeMoveBaseConfig:
    """Behaviour of the fake; times are on the ROS clock (sim time when /use_sim_time is set)."""

    action_name: str = "move_base"
    seconds_per_metre: float = 1.0      # travel pace [s/m]
    unreachable: list = field(default_factory=list)  # [[x, y], ...] goals that never finish [m]
    abort: list = field(default_factory=list)        # [[x, y], ...] goals that end ABORTED [m]
    match_radius_m: float = 0.1         # a goal within this of a listed point matches it [m]
    abort_after_s: float = 0.5          # delay before an ABORTED result [s]
    start_pose: list = field(default_factory=lambda: [0.0, 0.0, 0.0])  # [x, y, yaw] [m, m, rad]
    map_frame: str = "map"
    robot_frame: str = "base_footprint"
    rate_hz: float = 20.0               # motion and tf rate [Hz]
    log_topic: str = "fake_move_base/log"

    def __post_init__(self):
        for name in ("seconds_per_metre", "rate_hz"):
            if not getattr(self, name) > 0:
                raise ValueError(f"parameter ~{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("unreachable", "abort"):
            points = getattr(self, name)
            if not all(isinstance(p, (list, tuple)) and len(p) == 2 for p in points):
                raise ValueError(f"parameter ~{name} must be a list of [x, y] pairs, got {points!r}")
        if len(self.start_pose) != 3:
            raise ValueError(f"parameter ~start_pose must be [x, y, yaw], got {self.start_pose!r}")


class FakeMoveBase:
    """MoveBaseAction server with a straight-line fake pose, recording goals and cancels."""

    def __init__(self, config=None):
        self._cfg = config or FakeMoveBaseConfig()
        self._lock = threading.Lock()
        self._pose = [float(v) for v in self._cfg.start_pose]
        self._target = None  # (x, y, yaw) the pose moves to, or None
        self._events = []
        self._last_step_s = None
        self._server = None
        self._timer = None
        self._tf = None
        self._log_pub = None
        self._cancel_sub = None
        self._goal_poses = {}  # goal id → (x, y, yaw), to name what a cancel request was for
        self._current_id = None

    # --- inspection ----------------------------------------------------------------------------
    @property
    def events(self):
        """Copy of the event log: dicts with event, t [s], x, y [m], yaw [rad].

        Events: goal (received), cancel (a cancel request on the action's cancel topic), preempted
        (the goal ended after a cancel), superseded (replaced by a newer goal), succeeded, aborted.
        """
        with self._lock:
            return [dict(e) for e in self._events]

    def goals(self):
        """(x, y) of every goal received, in order."""
        return [(e["x"], e["y"]) for e in self.events if e["event"] == "goal"]

    def pose(self):
        with self._lock:
            return tuple(self._pose)

    # --- lifecycle -----------------------------------------------------------------------------
    def start(self):
        self._tf = tf2_ros.TransformBroadcaster()
        self._log_pub = rospy.Publisher(self._cfg.log_topic, String, queue_size=10, latch=True)
        self._server = actionlib.SimpleActionServer(self._cfg.action_name, MoveBaseAction,
                                                    execute_cb=self._execute, auto_start=False)
        self._cancel_sub = rospy.Subscriber(self._cfg.action_name + "/cancel", GoalID, self._on_cancel, queue_size=10)
        self._server.start()
        stop_action_status_at_shutdown(rospy, self._server)
        self._timer = rospy.Timer(rospy.Duration(1.0 / self._cfg.rate_hz), ShutdownGuard.for_node(rospy)(self._step))
        self._publish_log()
        return self

    def stop(self):
        if self._timer:
            self._timer.shutdown()
        if self._log_pub:
            self._log_pub.unregister()
        if self._cancel_sub:
            self._cancel_sub.unregister()

    # --- internals -----------------------------------------------------------------------------
    def _on_cancel(self, msg):
        with self._lock:
            pose = self._goal_poses.get(msg.id) if msg.id else self._goal_poses.get(self._current_id)
        x, y, yaw = pose if pose is not None else (float("nan"),) * 3
        self._record("cancel", x, y, yaw)

    def _record(self, event, x, y, yaw=0.0):
        with self._lock:
            self._events.append({"event": event, "t": rospy.get_time(), "x": x, "y": y, "yaw": yaw})
        self._publish_log()

    def _publish_log(self):
        with self._lock:
            text = json.dumps(self._events)
        self._log_pub.publish(String(data=text))

    def _matches(self, points, x, y):
        return any(math.hypot(px - x, py - y) <= self._cfg.match_radius_m for px, py in points)

    def _step(self, _event):
        now = rospy.get_time()
        with self._lock:
            dt = 0.0 if self._last_step_s is None else max(0.0, now - self._last_step_s)
            self._last_step_s = now
            if self._target is not None:
                tx, ty, tyaw = self._target
                dx, dy = tx - self._pose[0], ty - self._pose[1]
                gap = math.hypot(dx, dy)
                step = dt / self._cfg.seconds_per_metre
                if gap <= step:
                    self._pose = [tx, ty, tyaw]
                else:
                    self._pose = [self._pose[0] + dx / gap * step, self._pose[1] + dy / gap * step,
                                  math.atan2(dy, dx)]
            x, y, yaw = self._pose
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id = self._cfg.map_frame
        t.child_frame_id = self._cfg.robot_frame
        t.transform.translation.x, t.transform.translation.y = x, y
        t.transform.rotation = quaternion_from_yaw(yaw)
        self._tf.sendTransform(t)

    def _execute(self, goal):
        p = goal.target_pose.pose
        x, y = p.position.x, p.position.y
        yaw = yaw_from_quaternion(p.orientation) or 0.0
        with self._lock:
            self._current_id = self._server.current_goal.get_goal_id().id
            self._goal_poses[self._current_id] = (x, y, yaw)
        self._record("goal", x, y, yaw)
        blocked = self._matches(self._cfg.unreachable, x, y)
        aborting = self._matches(self._cfg.abort, x, y)
        started = rospy.get_time()
        with self._lock:
            self._target = None if (blocked or aborting) else (x, y, yaw)
        rate = rospy.Rate(self._cfg.rate_hz)
        while not rospy.is_shutdown():
            if self._server.is_preempt_requested():
                with self._lock:
                    self._target = None
                self._record("superseded" if self._server.is_new_goal_available() else "preempted", x, y, yaw)
                self._server.set_preempted()
                return
            if aborting and rospy.get_time() - started >= self._cfg.abort_after_s:
                self._record("aborted", x, y, yaw)
                self._server.set_aborted(MoveBaseResult(), "fake move_base: goal configured to abort")
                return
            with self._lock:
                arrived = self._target is not None and self._pose[:2] == [x, y]
            if arrived:
                with self._lock:
                    self._target = None
                self._record("succeeded", x, y, yaw)
                self._server.set_succeeded(MoveBaseResult())
                return
            try:
                rate.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                continue


def main(argv=None):
    rospy.init_node("fake_move_base", argv=argv if argv is not None else sys.argv, disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    values = {}
    for f in dataclasses.fields(FakeMoveBaseConfig):
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        values[f.name] = rospy.get_param("~" + f.name, default)
    try:
        config = FakeMoveBaseConfig(**values)
    except ValueError as exc:
        rospy.logfatal("fake_move_base: %s", exc)
        return 2
    fake = FakeMoveBase(config).start()
    rospy.loginfo("fake_move_base: serving '%s' (test stand-in, not a navigation stack)", config.action_name)
    spin(rospy)
    fake.stop()
    return 0
