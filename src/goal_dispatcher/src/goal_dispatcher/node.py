"""ROS wrapper of the goal dispatcher: the DispatchWaypoints action server in front of move_base.

All decisions are taken by `WaypointDispatch`; this module converts messages, looks up the robot
pose in tf, feeds events to it and carries out its commands.
"""
import dataclasses
import queue
import sys
import threading

import actionlib
import diagnostic_msgs.msg
import diagnostic_updater
import rospy
import tf2_geometry_msgs  # noqa: F401 - registers PoseStamped with tf2's transform()
import tf2_ros
from move_base_msgs.msg import MoveBaseAction

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin, stop_action_status_at_shutdown
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_msgs.msg import DispatchWaypointsAction, DispatchWaypointsResult, NavControlState
from goal_dispatcher import conversions
from goal_dispatcher.dispatcher import (
    BadWaypointsError,
    CancelGoal,
    ConfigError,
    DispatcherConfig,
    Finished,
    SendGoal,
    WaypointDispatch,
    clean_waypoints,
)


def read_config():
    """Read every ~parameter once into a validated DispatcherConfig (raises ConfigError)."""
    values = {}
    for f in dataclasses.fields(DispatcherConfig):
        values[f.name] = rospy.get_param("~" + f.name, f.default)
        if isinstance(f.default, float) and isinstance(values[f.name], int) and not isinstance(values[f.name], bool):
            values[f.name] = float(values[f.name])
    return DispatcherConfig(**values)


class GoalDispatcherNode:
    """DispatchWaypoints server `goal_dispatcher`; sends each waypoint to move_base in turn."""

    def __init__(self, config):
        self._cfg = config
        self._tf_buffer = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer)
        self._move_base = actionlib.SimpleActionClient(config.move_base_action, MoveBaseAction)
        self._events = None  # queue of the goal being executed; None between goals
        self._events_lock = threading.Lock()
        self._nav_paused = False
        self._nav_sub = rospy.Subscriber("/rfid_nav/state", NavControlState, self._on_nav_state, queue_size=10)
        self._server = actionlib.SimpleActionServer("goal_dispatcher", DispatchWaypointsAction,
                                                    execute_cb=self._execute, auto_start=False)
        stop_action_status_at_shutdown(rospy, self._server)
        self._diagnostics = diagnostic_updater.Updater()
        self._diagnostics.setHardwareID("none")
        self._diagnostics.add("goal_dispatcher", self._diagnose)
        self._diag_timer = None
        self._last_outcome = "no dispatch yet"

    def setup(self, timeout_s):
        """Start serving. move_base is waited for up to `timeout_s` here and again per goal (`move_base_wait_s`),
        so a navigation stack that comes up later is no failure."""
        if not self._move_base.wait_for_server(rospy.Duration(timeout_s)):
            rospy.logwarn("goal_dispatcher: move_base action server '%s' not up after %.0f s; goals will wait "
                          "%.0f s for it", self._cfg.move_base_action, timeout_s, self._cfg.move_base_wait_s)
        self._server.start()
        quiet = ShutdownGuard.for_node(rospy)  # a tick racing the shutdown (topics closed) stays quiet
        self._diag_timer = rospy.Timer(rospy.Duration(1.0), quiet(lambda _e: self._diagnostics.update()))
        rospy.loginfo("goal_dispatcher: serving; move_base action '%s'", self._cfg.move_base_action)
        return True

    def _diagnose(self, stat):
        """WARN while move_base is not connected; OK otherwise, with the last dispatch's summary."""
        connected = self._move_base.wait_for_server(rospy.Duration(0.01))
        with self._events_lock:
            busy = self._events is not None
        if connected:
            stat.summary(diagnostic_msgs.msg.DiagnosticStatus.OK, "dispatching" if busy else "idle")
        else:
            stat.summary(diagnostic_msgs.msg.DiagnosticStatus.WARN,
                         f"move_base action server '{self._cfg.move_base_action}' not seen yet")
        stat.add("last dispatch", self._last_outcome)
        return stat

    # --- callbacks (other threads) -------------------------------------------------------------
    def _on_nav_state(self, msg):
        paused = conversions.nav_state_pauses(msg)
        with self._events_lock:
            self._nav_paused = paused
            if self._events is not None:
                self._events.put(("nav", paused))

    def _post(self, event):
        with self._events_lock:
            if self._events is not None:
                self._events.put(event)

    # --- goal execution (action server thread) -------------------------------------------------
    def _abort(self, message):
        rospy.logwarn("goal_dispatcher: goal refused: %s", message)
        self._last_outcome = f"refused: {message}"
        self._server.set_aborted(DispatchWaypointsResult(message=message), message)

    def _to_waypoints(self, goal):
        """Waypoints in the map frame, or raise BadWaypointsError naming the waypoint and its frame."""
        waypoints, unset = [], 0
        for i, stamped in enumerate(goal.waypoints):
            frame = stamped.header.frame_id.lstrip("/")
            pose = stamped
            if frame and frame != self._cfg.map_frame:
                try:
                    pose = self._tf_buffer.transform(stamped, self._cfg.map_frame,
                                                     rospy.Duration(self._cfg.transform_timeout_s))
                except tf2_ros.TransformException as exc:
                    raise BadWaypointsError(f"waypoint {i} is in frame '{frame}', which cannot be transformed to "
                                       f"'{self._cfg.map_frame}' ({exc}); send map-frame waypoints or publish that "
                                       "transform") from exc
            waypoint, orientation_set = conversions.pose_to_waypoint(pose.pose)
            unset += 0 if orientation_set else 1
            waypoints.append(waypoint)
        return waypoints, unset

    def _robot_pose(self):
        """(x [m], y [m], yaw [rad] or None) of the robot in the map frame, or None before tf has it."""
        try:
            t = self._tf_buffer.lookup_transform(self._cfg.map_frame, self._cfg.robot_frame, rospy.Time(0))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
            rospy.logwarn_throttle(10.0, "goal_dispatcher: no tf %s→%s yet: passed waypoints are not detected "
                                   "and ETAs start at the current waypoint", self._cfg.map_frame, self._cfg.robot_frame)
            return None
        return conversions.transform_to_robot_pose(t.transform)

    def _execute(self, goal):
        zone = goal.zone or "(no zone)"
        try:
            raw, unset = self._to_waypoints(goal)
            cleaned = clean_waypoints(raw, self._cfg.duplicate_tolerance_m, self._cfg.duplicate_yaw_tolerance_rad)
        except BadWaypointsError as exc:
            self._abort(f"zone {zone}: {exc}")
            return
        if unset:
            cleaned.notes.append(f"{unset} waypoint(s) without orientation: yaw 0 used")
        if not self._move_base.wait_for_server(rospy.Duration(self._cfg.move_base_wait_s)):
            self._abort(f"zone {zone}: move_base action server '{self._cfg.move_base_action}' not available after "
                        f"{self._cfg.move_base_wait_s:.1f} s; start the navigation stack (or set "
                        "~move_base_action)")
            return
        events = queue.Queue()
        with self._events_lock:
            self._events = events
            paused = self._nav_paused
        try:
            self._run(zone, cleaned, events, paused)
        finally:
            with self._events_lock:
                self._events = None

    def _run(self, zone, cleaned, events, paused):
        dispatch = WaypointDispatch(cleaned, self._cfg)
        rospy.loginfo("goal_dispatcher: zone %s: dispatching %d waypoint(s)%s", zone, len(cleaned.waypoints),
                      "; " + "; ".join(cleaned.notes) if cleaned.notes else "")
        rate = rospy.Rate(self._cfg.pose_check_rate_hz)
        pose = self._robot_pose()
        xy, yaw = (pose[:2], pose[2]) if pose is not None else (None, None)
        done = self._carry_out(dispatch.start(rospy.get_time(), paused=paused, robot_xy=xy, robot_yaw_rad=yaw))
        while done is None and not rospy.is_shutdown():
            now = rospy.get_time()
            commands = []
            while True:
                try:
                    event = events.get_nowait()
                except queue.Empty:
                    break
                if event[0] == "nav":
                    commands += dispatch.on_nav_state(now, event[1])
                else:
                    commands += dispatch.on_goal_done(now, event[1], event[2])
            pose = self._robot_pose()
            if pose is not None:
                commands += dispatch.on_pose(now, *pose)
            commands += dispatch.on_tick(now)
            if self._server.is_preempt_requested():
                commands += dispatch.preempt(now)
            done = self._carry_out(commands)
            if done is None:
                self._server.publish_feedback(conversions.progress_to_feedback(dispatch.progress(now)))
                try:
                    rate.sleep()
                except rospy.ROSTimeMovedBackwardsException:
                    continue
                except rospy.ROSInterruptException:
                    break
        if done is None:  # node shutting down
            self._move_base.cancel_all_goals()
            done = Finished(preempted=True)
            dispatch.preempt(rospy.get_time())
        summary = dispatch.summary(rospy.get_time())
        result = conversions.summary_to_result(summary)
        message = f"zone {zone}: {summary.message}"
        result.message = message
        self._server.publish_feedback(conversions.progress_to_feedback(dispatch.progress(rospy.get_time())))
        rospy.loginfo("goal_dispatcher: %s", message)
        self._last_outcome = message
        if done.preempted:
            self._server.set_preempted(result, message)
        else:
            self._server.set_succeeded(result, message)

    def _carry_out(self, commands):
        """Execute the dispatcher's commands; returns the Finished command when there is one."""
        finished = None
        for command in commands:
            if isinstance(command, CancelGoal):
                self._move_base.cancel_goal()
            elif isinstance(command, SendGoal):
                goal = conversions.waypoint_to_move_base_goal(command.waypoint, self._cfg.map_frame, rospy.Time.now())
                token = command.token
                self._move_base.send_goal(
                    goal, done_cb=lambda state, _result, token=token: self._post(
                        ("done", token, conversions.outcome_from_status(state))))
                rospy.logdebug("goal_dispatcher: sent waypoint %d (%.2f, %.2f, %.2f)", command.index,
                               command.waypoint.x, command.waypoint.y, command.waypoint.yaw)
            elif isinstance(command, Finished):
                finished = command
        return finished


def main(argv=None):
    rospy.init_node("goal_dispatcher", argv=argv if argv is not None else sys.argv, disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    try:
        config = read_config()
    except ConfigError as exc:
        rospy.logfatal("goal_dispatcher: %s", exc)
        return 2
    node = GoalDispatcherNode(config)
    if not node.setup(timeout_s=2.0):
        return 1
    spin(rospy)
    return 0

