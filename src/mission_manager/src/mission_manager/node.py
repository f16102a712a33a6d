"""ROS wrapper of the mission manager: detect_zone service, recognition and mission actions.

Thin on purpose: the logic lives in site.py, qr.py and mission.py; this module turns ROS messages,
services and actions into calls on them (the `ports` the runners use).
"""
import datetime
import json
import math
import os
import subprocess
import sys
import threading
import time

import actionlib
import dynamic_reconfigure.client
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry, Path
from nav_msgs.srv import LoadMap, LoadMapRequest
from sensor_msgs.msg import Image, LaserScan
from std_msgs.msg import String
from std_srvs.srv import SetBool, SetBoolRequest, Trigger, TriggerRequest

from advanrobot_common.shutdown import install_signal_shutdown, spin, stop_action_status_at_shutdown
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_msgs.msg import (
    DispatchWaypointsAction,
    DispatchWaypointsGoal,
    MissionAction,
    MissionFeedback,
    MissionResult,
    RecognitionAction,
    RecognitionFeedback,
    RecognitionResult,
    TagReadArray,
)
from advanrobot_msgs.srv import DetectZone, DetectZoneResponse, SetRecording, SetRecordingRequest
from mission_manager import conversions
from mission_manager.config import ConfigError, MissionManagerConfig
from mission_manager.layout import LayoutCheck, MapFileError, OccupancyMap
from mission_manager.mission import (
    ABORTED,
    PREEMPTED,
    SUCCEEDED,
    DispatchOutcome,
    MissionError,
    MissionRunner,
    MissionSettings,
    RecognitionRunner,
)
from mission_manager.qr import Detection, DetectStatus, ZoneDetector
from mission_manager.site import Site, SiteError
from mission_manager.tuning import TunerSettings

_ACTION_STATE = {GoalStatus.SUCCEEDED: SUCCEEDED, GoalStatus.PREEMPTED: PREEMPTED, GoalStatus.RECALLED: PREEMPTED}


class _RosPorts:
    """The robot as the runners see it: every call is a ROS service, action, topic or subprocess."""

    def __init__(self, node, server, feedback_type):
        self._node = node
        self._server = server
        self._feedback_type = feedback_type
        self._cfg = node.cfg

    # time, odometry, preemption
    def now(self):
        return rospy.get_time()

    def wall_time(self):
        return datetime.datetime.now(tz=datetime.timezone.utc)

    def distance(self):
        return self._node.odometer.distance

    def preempt_requested(self):
        return self._server.is_preempt_requested() or rospy.is_shutdown()

    def sleep(self, seconds):
        try:
            rospy.sleep(seconds)
        except rospy.ROSInterruptException:
            return False
        return not rospy.is_shutdown()

    # mission
    def publish_feedback(self, **fields):
        if self._feedback_type is RecognitionFeedback:
            fields.setdefault("waypoints", self._node.recorded_waypoints)
        self._server.publish_feedback(self._feedback_type(**fields))

    def _call(self, name, srv_type, request):
        try:
            rospy.wait_for_service(name, timeout=self._cfg.server_timeout_s)
            return rospy.ServiceProxy(name, srv_type)(request), ""
        except rospy.ROSException as err:
            return None, f"service {name} not available within {self._cfg.server_timeout_s} s ({err})"
        except rospy.ServiceException as err:
            return None, f"service {name} failed: {err}"

    def change_map(self, map_file):
        resp, why = self._call("change_map", LoadMap, LoadMapRequest(map_url=map_file))
        if resp is None:
            return False, why
        if resp.result != 0:  # nav_msgs/LoadMap RESULT_SUCCESS
            return False, f"change_map answered result {resp.result} for {map_file}"
        return True, ""

    def set_initial_pose(self, pose):
        pub = self._node.initial_pose_pub
        deadline = rospy.get_time() + self._cfg.server_timeout_s
        while pub.get_num_connections() == 0 and rospy.get_time() < deadline and not rospy.is_shutdown():
            rospy.sleep(0.05)
        if pub.get_num_connections() == 0:
            rospy.logwarn("mission_manager: nobody listens on /initialpose; is amcl (or its stand-in) running?")
        pub.publish(conversions.initial_pose(pose, rospy.Time.now(), self._cfg.initial_pose_std_xy_m,
                                             self._cfg.initial_pose_std_yaw_rad))

    def rfid_control(self, active, reset):
        """A new inventory (reset) and whether one is in progress in this zone (rfid_driven_nav's ~activate; its
        ~enable is the operator's configuration, A or B/C, and is left alone)."""
        if reset:
            resp, why = self._call("rfid_driven_nav/reset", Trigger, TriggerRequest())
            if resp is None or not resp.success:
                return False, why or resp.message
        resp, why = self._call("rfid_driven_nav/activate", SetBool, SetBoolRequest(data=active))
        if resp is None or not resp.success:
            return False, why or resp.message
        return True, ""

    def rfid_configure(self, values):
        """Sets rfid_driven_nav parameters through its dynamic_reconfigure server: (ok, why, previous values)."""
        try:
            client = dynamic_reconfigure.client.Client("rfid_driven_nav", timeout=self._cfg.server_timeout_s)
        except rospy.ROSException as err:
            return False, f"rfid_driven_nav's dynamic_reconfigure not available ({err})", {}
        try:
            current = client.get_configuration(timeout=self._cfg.server_timeout_s)
            if current is None:
                return False, "rfid_driven_nav did not answer get_configuration", {}
            previous = {k: current[k] for k in values}
            applied = client.update_configuration(values)
        except (rospy.ROSException, rospy.ServiceException, KeyError,
                dynamic_reconfigure.DynamicReconfigureParameterException) as err:
            return False, f"reconfigure failed: {err}", {}
        finally:
            client.close()
        refused = {k: v for k, v in values.items() if not math.isclose(float(applied.get(k, math.nan)), v)}
        if refused:   # rfid_driven_nav refuses invalid values and keeps the old ones (its log says why)
            return False, f"values refused, kept {({k: applied.get(k) for k in refused})}", previous
        return True, "", previous

    def start_layout_check(self, zone):
        self._node.start_layout_check(zone)

    def finish_layout_check(self):
        return self._node.finish_layout_check()

    def start_items(self):
        self._node.mission_epcs = set()

    def items_seen(self):
        return len(self._node.mission_epcs)

    def start_zone_items(self, collect):
        """Collect the zone's EPCs from now on (its raw items), or stop collecting (None: no work per batch)."""
        self._node.zone_epcs = set() if collect else None

    def zone_items(self):
        """The EPCs read since start_zone_items (this zone's inventory), as a frozenset."""
        return frozenset(self._node.zone_epcs)

    def _wait_for_server(self, client):
        """Wait up to ~server_timeout_s of wall time (a ROS-time timeout shrinks by the real-time factor)."""
        deadline = time.monotonic() + self._cfg.server_timeout_s
        while not client.wait_for_server(rospy.Duration(0.1)):
            if time.monotonic() > deadline or rospy.is_shutdown():
                return False
        return True

    def _run_action(self, client, name, goal, timeout_s, feedback_cb=None):
        if not self._wait_for_server(client):
            return ABORTED, None, f"action server {name} not available within {self._cfg.server_timeout_s} s"
        client.send_goal(goal, feedback_cb=feedback_cb)
        deadline = rospy.get_time() + timeout_s if timeout_s else None
        while not client.wait_for_result(rospy.Duration(0.1)):
            if self.preempt_requested():
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(self._cfg.server_timeout_s))
                return PREEMPTED, client.get_result(), "cancelled"
            if deadline is not None and rospy.get_time() > deadline:
                client.cancel_goal()
                client.wait_for_result(rospy.Duration(self._cfg.server_timeout_s))
                return ABORTED, client.get_result(), f"{name} goal timed out after {timeout_s} s"
        state = client.get_state()
        return _ACTION_STATE.get(state, ABORTED), client.get_result(), client.get_goal_status_text()

    def dispatch(self, zone, waypoints, on_feedback):
        stamp = rospy.Time.now()
        goal = DispatchWaypointsGoal(zone=zone, waypoints=[conversions.pose2d_to_pose_stamped(w, stamp)
                                                           for w in waypoints])
        state, result, why = self._run_action(self._node.dispatcher, "goal_dispatcher", goal, None,
                                              lambda fb: on_feedback(fb.reached, fb.passed, fb.skipped))
        if result is None:
            return DispatchOutcome(state, total=len(waypoints), message=why)
        return DispatchOutcome(state, total=result.total, reached=result.reached, passed=result.passed,
                               skipped=result.skipped, message=result.message or why)

    def drive_to(self, pose, timeout_s):
        goal = MoveBaseGoal(target_pose=conversions.pose2d_to_pose_stamped(pose, rospy.Time.now()))
        state, _result, why = self._run_action(self._node.move_base, "move_base", goal, timeout_s)
        return state, why

    # recognition
    def start_recording(self, zone):
        resp, why = self._call("goal_profiler/recording", SetRecording, SetRecordingRequest(start=True, zone=zone))
        return (resp is not None and resp.success), (why or resp.message)

    def stop_recording(self, output_file):
        resp, why = self._call("goal_profiler/recording", SetRecording,
                               SetRecordingRequest(start=False, output_file=output_file))
        if resp is None:
            return False, why, 0, 0.0
        return resp.success, resp.message, resp.waypoints, resp.distance

    def detect(self):
        return self._node.detect_latest(thorough=False)   # polled: the quick pass, the next frame comes soon

    def robot_pose(self):
        """The robot's pose in the mapping's frame (tf map → base_footprint, the latest), waited for up to
        ~server_timeout_s of wall time: (Pose2D, '') or (None, why)."""
        deadline = time.monotonic() + self._cfg.server_timeout_s
        while True:
            try:
                t = self._node.tf_buffer.lookup_transform("map", "base_footprint", rospy.Time(0))
                return conversions.transform_to_pose2d(t.transform), ""
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as err:
                if time.monotonic() > deadline or rospy.is_shutdown():
                    return None, (f"no tf map -> base_footprint within {self._cfg.server_timeout_s} s ({err}); "
                                  "is the mapping node (gmapping) running?")
            time.sleep(0.05)

    def save_map(self, basename):
        basename = os.path.abspath(basename)   # map_saver writes `image:` relative to its working directory else
        argv = [*self._cfg.map_saver_cmd, basename]
        try:
            done = subprocess.run(argv, capture_output=True, text=True, timeout=self._cfg.map_saver_timeout_s,
                                  check=False)
        except FileNotFoundError:
            return False, f"map saver command {argv[0]!r} not found; check ~map_saver_cmd"
        except subprocess.TimeoutExpired:
            return False, (f"{' '.join(argv)} did not finish within {self._cfg.map_saver_timeout_s} s; "
                           "is /map published?")
        if done.returncode != 0 or not os.path.isfile(basename + ".yaml"):
            tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
            return False, f"{' '.join(argv)} exited {done.returncode} without writing {basename}.yaml: {tail}"
        return True, ""


class MissionManagerNode:
    def __init__(self, cfg):
        self.cfg = cfg
        self.site = None
        self.detector = None
        self.odometer = conversions.Odometer()
        self.mission_epcs = set()     # distinct EPCs on /rfid/reads since the mission began
        self.zone_epcs = None         # ... since the current zone began: its raw items (None: not collected)
        self._layout = None           # LayoutCheck of the zone being dispatched
        self._last_layout_scan = -math.inf
        self.recorded_waypoints = 0
        self._latest_image = None
        self._busy = threading.Lock()

    def setup(self, timeout_s):
        """Loads the site and starts the interfaces; returns False (after logging why) on failure."""
        try:
            self.site = Site.load(self.cfg.site_dir)
        except SiteError as err:
            rospy.logfatal(f"mission_manager: {err}")
            return False
        self.detector = ZoneDetector(self.site.zone_for_payload, self.cfg.max_offset_fraction)
        self.initial_pose_pub = rospy.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=1)
        self.site_pub = rospy.Publisher("mission_manager/site", String, queue_size=1, latch=True)
        rospy.Subscriber("/camera/color/image_raw", Image, self._on_image, queue_size=1, buff_size=2 ** 24)
        rospy.Subscriber("/odom", Odometry, self._on_odom, queue_size=20)
        rospy.Subscriber("/rfid/reads", TagReadArray, self._on_reads, queue_size=100)
        rospy.Subscriber("/scan", LaserScan, self._on_scan, queue_size=1)
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.robot_pose_pub = rospy.Publisher("mission_manager/robot_pose", PoseStamped, queue_size=1)
        threading.Thread(target=self._publish_robot_pose, name="robot_pose", daemon=True).start()
        rospy.Subscriber("goal_profiler/waypoints", Path, self._on_path, queue_size=1)
        self.dispatcher = actionlib.SimpleActionClient("goal_dispatcher", DispatchWaypointsAction)
        self.move_base = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        rospy.Service("detect_zone", DetectZone, self._on_detect)
        self.mission_server = actionlib.SimpleActionServer("mission", MissionAction, self._execute_mission,
                                                           auto_start=False)
        self.recognition_server = actionlib.SimpleActionServer("recognition", RecognitionAction,
                                                               self._execute_recognition, auto_start=False)
        self.mission_server.start()
        self.recognition_server.start()
        for server in (self.mission_server, self.recognition_server):
            stop_action_status_at_shutdown(rospy, server)
        for zone in self.site.zones:
            why = zone.map_error() if zone.mapped else ""
            if why:   # the zone is refused by missions with the same message
                rospy.logerr(f"mission_manager: zone {zone.name}: {why}")
        self.publish_site()
        rospy.loginfo(f"mission_manager: site {self.site.name} with zones {self.site.zone_names()} "
                      f"({sum(z.mapped for z in self.site.zones)} mapped)")
        return True

    # ---- topics
    def _publish_robot_pose(self, period_s=0.2):
        """The robot in the map frame from tf (map -> base_footprint) for the interface's maps: /amcl_pose exists only
        while amcl runs, not while gmapping maps a zone; tf holds the pose whichever node publishes map -> odom.
        Every `period_s` of wall time (a fast sim clock must not multiply the rate), when tf has a newer pose."""
        last = None
        while not rospy.is_shutdown():
            time.sleep(period_s)
            try:
                t = self.tf_buffer.lookup_transform("map", "base_footprint", rospy.Time(0))
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                continue   # nothing maps or localises yet
            if last is not None and t.header.stamp <= last:
                continue
            last = t.header.stamp
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = t.header.stamp, "map"
            msg.pose.position.x, msg.pose.position.y = t.transform.translation.x, t.transform.translation.y
            msg.pose.orientation = t.transform.rotation
            try:
                self.robot_pose_pub.publish(msg)
            except rospy.ROSException:   # shutting down
                return

    def _on_image(self, msg):
        self._latest_image = (rospy.get_time(), msg)

    def _on_odom(self, msg):
        self.odometer.update(msg.pose.pose.position.x, msg.pose.pose.position.y)

    def _on_reads(self, msg):
        self.mission_epcs.update(r.epc for r in msg.reads)   # one set per mission: replaced, never shared
        zone_epcs = self.zone_epcs   # read once: the mission thread may replace it meanwhile
        if zone_epcs is not None:
            zone_epcs.update(r.epc for r in msg.reads)

    def _on_path(self, msg):
        self.recorded_waypoints = len(msg.poses)

    # ---- layout check (remapping suggestion)
    def start_layout_check(self, zone):
        try:
            self._layout = LayoutCheck(OccupancyMap.from_yaml(zone.map_file), self.cfg.layout_tolerance_m)
        except MapFileError as err:
            rospy.logwarn(f"mission_manager: no laser-vs-map check in zone {zone.name}: {err}")
            self._layout = None

    def finish_layout_check(self):
        check, self._layout = self._layout, None
        return None if check is None else check.mean()

    def _on_scan(self, msg):
        check = self._layout
        now = rospy.get_time()
        if check is None or now - self._last_layout_scan < self.cfg.layout_scan_period_s:
            return
        self._last_layout_scan = now
        try:
            t = self.tf_buffer.lookup_transform("map", msg.header.frame_id, msg.header.stamp, rospy.Duration(0.5))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as err:
            rospy.logwarn_throttle(60.0, f"mission_manager: scan skipped by the layout check, "
                                         f"no map->{msg.header.frame_id}: {err}")
            return
        pose = (t.transform.translation.x, t.transform.translation.y,
                conversions.quaternion_to_yaw(t.transform.rotation))
        check.add_scan(pose, msg.angle_min, msg.angle_increment, msg.ranges, msg.range_min, msg.range_max)

    def publish_site(self):
        self.site_pub.publish(String(data=json.dumps(self.site.summary())))

    # ---- detection
    def _detect_image(self, msg, thorough=True):
        try:
            return self.detector.detect(conversions.image_to_array(msg), thorough)
        except conversions.ImageError as err:
            return Detection(DetectStatus.NO_IMAGE, f"cannot read the camera image: {err}")

    def detect_latest(self, thorough=True):
        latest = self._latest_image
        if latest is None:
            return Detection(DetectStatus.NO_IMAGE, "no image on /camera/color/image_raw yet; check the camera")
        received, msg = latest
        if rospy.get_time() - received > self.cfg.image_max_age_s:
            return Detection(DetectStatus.NO_IMAGE, f"the last camera image is older than {self.cfg.image_max_age_s} "
                                                    "s; check the camera")
        return self._detect_image(msg, thorough)

    def _on_detect(self, req):
        detection = self.detect_latest() if req.image.width == 0 else self._detect_image(req.image)
        resp = DetectZoneResponse(status=int(detection.status), message=detection.message, payload=detection.payload)
        if detection.zone is not None:
            resp.zone = conversions.zone_to_msg(detection.zone)
        if detection.status == DetectStatus.OK and detection.zone.start is not None:
            resp.pose = conversions.initial_pose(detection.zone.start, rospy.Time.now(),
                                                 self.cfg.initial_pose_std_xy_m, self.cfg.initial_pose_std_yaw_rad)
        return resp

    # ---- actions
    def _execute_mission(self, goal):
        if not self._busy.acquire(blocking=False):
            self.mission_server.set_aborted(MissionResult(message="busy with another mission or recognition"))
            return
        try:
            settings = MissionSettings(settle_s=self.cfg.settle_s, cross_timeout_s=self.cfg.cross_timeout_s,
                                       goto_end_after_dispatch=self.cfg.goto_end_after_dispatch,
                                       remap_skip_fraction=self.cfg.remap_skip_fraction,
                                       remap_scan_fraction=self.cfg.remap_scan_fraction,
                                       tuner=TunerSettings(miss_tolerance=self.cfg.tuning_miss_tolerance,
                                                           history=self.cfg.tuning_history,
                                                           confidence_z=self.cfg.tuning_confidence_z,
                                                           max_trials=self.cfg.tuning_max_trials))
            runner = MissionRunner(self.site, settings, _RosPorts(self, self.mission_server, MissionFeedback))
            try:
                outcome = runner.run(goal.start_zone, list(goal.zones))
            except MissionError as err:
                rospy.logwarn(f"mission_manager: mission refused: {err}")
                self.mission_server.set_aborted(MissionResult(message=str(err)))
                return
            result = MissionResult(zones=[conversions.summary_to_msg(s) for s in outcome.zones], items=outcome.items,
                                   duration=outcome.duration, distance=outcome.distance, message=outcome.message)
            self.publish_site()
            rospy.loginfo(f"mission_manager: mission {outcome.status}: {outcome.message}")
            for zone in self.site.zones:
                if zone.name in goal.zones and zone.state.last_mission:
                    rospy.loginfo(f"mission_manager: zone {zone.name}: last mission {zone.state.last_mission}"
                                  + (f"; {zone.state.remap_reason}" if zone.state.remap_suggested else ""))
            {SUCCEEDED: self.mission_server.set_succeeded, PREEMPTED: self.mission_server.set_preempted}.get(
                outcome.status, self.mission_server.set_aborted)(result, outcome.message)
        finally:
            self._busy.release()

    def _execute_recognition(self, goal):
        if not self._busy.acquire(blocking=False):
            self.recognition_server.set_aborted(RecognitionResult(message="busy with a mission or recognition"))
            return
        try:
            try:
                self.site.zone(goal.zone)
            except KeyError as err:
                self.recognition_server.set_aborted(RecognitionResult(message=err.args[0]))
                return
            runner = RecognitionRunner(self.site, _RosPorts(self, self.recognition_server, RecognitionFeedback),
                                       poll_s=self.cfg.recognition_poll_s)
            outcome = runner.run(goal.zone)
            self.publish_site()
            result = RecognitionResult(success=outcome.success, map_file=outcome.map_file,
                                       waypoints_file=outcome.waypoints_file, waypoints=outcome.waypoints,
                                       distance=outcome.distance, duration=outcome.duration, message=outcome.message)
            rospy.loginfo(f"mission_manager: recognition {outcome.status}: {outcome.message}")
            if outcome.status == PREEMPTED:
                self.recognition_server.set_preempted(result, outcome.message)
            elif outcome.success:
                self.recognition_server.set_succeeded(result, outcome.message)
            else:
                self.recognition_server.set_aborted(result, outcome.message)
        finally:
            self._busy.release()


def main():
    rospy.init_node("mission_manager", disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    try:
        cfg = MissionManagerConfig.from_params(lambda name, default: rospy.get_param("~" + name, default))
    except ConfigError as err:
        rospy.logfatal(f"mission_manager: {err}")
        sys.exit(2)
    node = MissionManagerNode(cfg)
    if not node.setup(timeout_s=cfg.server_timeout_s):
        sys.exit(1)
    spin(rospy)
