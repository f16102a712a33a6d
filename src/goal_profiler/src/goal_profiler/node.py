"""ROS wrapper of the goal profiler: tf sampling, the recording and edit services, Path and markers."""
import dataclasses
import datetime
import sys
import threading

import diagnostic_msgs.msg
import diagnostic_updater
import rospy
import tf2_geometry_msgs  # noqa: F401 - registers PoseStamped with tf2's transform()
import tf2_ros
from nav_msgs.msg import Path
from visualization_msgs.msg import MarkerArray

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_msgs.srv import (
    EditWaypoint,
    EditWaypointRequest,
    EditWaypointResponse,
    SetRecording,
    SetRecordingResponse,
)
from goal_profiler import conversions
from goal_profiler.recorder import ConfigError, ProfilerConfig
from goal_profiler.session import ProfilerSession

_TF_ERRORS = (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException)


def read_config():
    """Read every ~parameter once into a validated ProfilerConfig (raises ConfigError)."""
    values = {}
    for f in dataclasses.fields(ProfilerConfig):
        value = rospy.get_param("~" + f.name, f.default)
        if isinstance(f.default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        values[f.name] = value
    return ProfilerConfig(**values)


def _utc_now_iso():
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


class GoalProfilerNode:
    """Services goal_profiler/recording and goal_profiler/edit; topics goal_profiler/waypoints and /markers."""

    def __init__(self, config):
        self._cfg = config
        self._lock = threading.Lock()
        self._session = ProfilerSession(config)
        self._tf_buffer = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer)
        self._tf_missing_since = None
        self._last_tf_error = ""
        self._path_pub = rospy.Publisher("goal_profiler/waypoints", Path, queue_size=1, latch=True)
        self._marker_pub = rospy.Publisher("goal_profiler/markers", MarkerArray, queue_size=1, latch=True)
        self._diagnostics = diagnostic_updater.Updater()
        self._diagnostics.setHardwareID("none")
        self._diagnostics.add("goal_profiler", self._diagnose)
        self._timer = None
        self._services = []

    def setup(self, timeout_s):
        """Start sampling and serving; tf is waited for while recording, so nothing can fail here."""
        del timeout_s
        self._services = [
            rospy.Service("goal_profiler/recording", SetRecording, self._on_recording),
            rospy.Service("goal_profiler/edit", EditWaypoint, self._on_edit),
        ]
        quiet = ShutdownGuard.for_node(rospy)  # a tick racing the shutdown (topics closed) stays quiet
        self._timer = rospy.Timer(rospy.Duration(1.0 / self._cfg.sample_rate_hz), quiet(self._on_timer))
        self._publish([])
        rospy.loginfo("goal_profiler: ready; sampling tf %s→%s at %.1f Hz while recording", self._cfg.map_frame,
                      self._cfg.robot_frame, self._cfg.sample_rate_hz)
        return True

    # --- helpers -------------------------------------------------------------------------------
    def _robot_pose(self):
        t = self._tf_buffer.lookup_transform(self._cfg.map_frame, self._cfg.robot_frame, rospy.Time(0))
        return conversions.transform_to_pose(t)

    def _publish(self, waypoints):
        stamp = rospy.Time.now()
        self._path_pub.publish(conversions.waypoints_to_path(waypoints, self._cfg.map_frame, stamp))
        self._marker_pub.publish(conversions.waypoints_to_markers(waypoints, self._cfg.map_frame, stamp))

    def _diagnose(self, stat):
        with self._lock:
            recording, missing = self._session.recording, self._tf_missing_since
            count = len(self._session.waypoints())
        if recording and missing is not None:
            stat.summary(diagnostic_msgs.msg.DiagnosticStatus.WARN,
                         f"no tf {self._cfg.map_frame}→{self._cfg.robot_frame}: {self._last_tf_error}")
        else:
            stat.summary(diagnostic_msgs.msg.DiagnosticStatus.OK, "recording" if recording else "idle")
        stat.add("recording", str(recording))
        stat.add("waypoints", str(count))
        return stat

    # --- callbacks -----------------------------------------------------------------------------
    def _on_timer(self, _event):
        self._diagnostics.update()
        with self._lock:
            if not self._session.recording:
                return
        now = rospy.get_time()
        try:
            x, y, yaw = self._robot_pose()
        except _TF_ERRORS as exc:
            self._last_tf_error = str(exc)
            if self._tf_missing_since is None:
                self._tf_missing_since = now
            if now - self._tf_missing_since >= self._cfg.tf_warn_after_s:
                rospy.logwarn_throttle(10.0, "goal_profiler: no tf %s→%s for %.0f s while recording; waiting "
                                       "(is localisation running?): %s", self._cfg.map_frame, self._cfg.robot_frame,
                                       now - self._tf_missing_since, exc)
            return
        if self._tf_missing_since is not None:
            rospy.loginfo("goal_profiler: tf %s→%s is back", self._cfg.map_frame, self._cfg.robot_frame)
            self._tf_missing_since = None
        with self._lock:
            changed = self._session.sample(now, x, y, yaw)
            waypoints = self._session.waypoints() if changed else None
        if waypoints is not None:
            self._publish(waypoints)

    def _on_recording(self, req):
        with self._lock:
            if req.start:
                outcome = self._session.start(req.zone)
            else:
                outcome = self._session.stop(req.output_file, _utc_now_iso())
            waypoints = self._session.waypoints()
        (rospy.loginfo if outcome.success else rospy.logwarn)("goal_profiler: %s", outcome.message)
        self._publish(waypoints)
        return SetRecordingResponse(success=outcome.success, message=outcome.message, waypoints=outcome.waypoints,
                                    distance=outcome.distance_m)

    def _edit_pose(self, stamped):
        """(x, y, yaw) in the map frame of an ADD request: its pose, or the robot's when frame_id is empty."""
        frame = stamped.header.frame_id.lstrip("/")
        if not frame:
            return self._robot_pose()
        if frame != self._cfg.map_frame:
            stamped = self._tf_buffer.transform(stamped, self._cfg.map_frame, rospy.Duration(1.0))
        return conversions.pose_to_xyyaw(stamped.pose)

    def _count(self):
        with self._lock:
            return len(self._session.waypoints())

    def _on_edit(self, req):
        if req.operation == EditWaypointRequest.ADD:
            try:
                x, y, yaw = self._edit_pose(req.pose)
            except tf2_ros.TransformException as exc:
                frame = req.pose.header.frame_id or self._cfg.robot_frame
                return EditWaypointResponse(success=False, count=self._count(),
                                            message=f"not added: no transform from '{frame}' to "
                                                    f"'{self._cfg.map_frame}' ({exc}); give a map-frame pose")
            with self._lock:
                outcome = self._session.add(req.index, x, y, yaw)
        elif req.operation == EditWaypointRequest.DROP:
            with self._lock:
                outcome = self._session.drop(req.index)
        else:
            return EditWaypointResponse(success=False, count=self._count(),
                                        message=f"unknown operation {req.operation}: use ADD (0) or DROP (1)")
        with self._lock:
            waypoints = self._session.waypoints()
        rospy.loginfo("goal_profiler: edit: %s", outcome.message)
        self._publish(waypoints)
        return EditWaypointResponse(success=outcome.success, message=outcome.message, count=len(waypoints))


def main(argv=None):
    rospy.init_node("goal_profiler", argv=argv if argv is not None else sys.argv, disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    try:
        config = read_config()
    except ConfigError as exc:
        rospy.logfatal("goal_profiler: %s", exc)
        return 2
    node = GoalProfilerNode(config)
    if not node.setup(timeout_s=10.0):
        return 1
    spin(rospy)
    return 0
