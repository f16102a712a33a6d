"""ROS wrappers of the navigation stand-ins: map_server, amcl, move_base, slam_gmapping, map_saver.

Each class reads its parameters once into a validated config, builds publishers, subscribers,
services and actions with the names of the real node, and delegates the work to a plain logic
class (map_io, localization_standin, move_base_standin, mapping_standin). The stand-ins only
use standard interfaces (/map, /scan, tf, /odom) except where a stand-in replaces an estimator:
the amcl and gmapping stand-ins read the simulator's /sim/ground_truth instead of estimating.
See docs/navigation.md for every topic, service, action and parameter.
"""
from __future__ import annotations

import argparse
import contextlib
import math
import sys
import threading
import time

import actionlib
import numpy as np
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Pose2D, PoseArray, PoseStamped, PoseWithCovarianceStamped, Twist
from move_base_msgs.msg import MoveBaseAction, MoveBaseActionGoal, MoveBaseFeedback, MoveBaseResult
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry, Path
from nav_msgs.srv import GetMap, GetMapResponse, GetPlan, GetPlanResponse, LoadMap, LoadMapResponse
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty, EmptyResponse

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin, stop_action_status_at_shutdown
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_sim import nav_conversions as conv
from advanrobot_sim.costmap import CostmapConfig
from advanrobot_sim.follower import FollowerConfig
from advanrobot_sim.localization_standin import (
    AmclUpdateRule,
    LocalizationConfig,
    LocalizationStandin,
    obstacle_ahead_or_behind,
    on_free_cell,
)
from advanrobot_sim.map_io import MapError, load_map, read_frame_record, save_map, write_frame_record
from advanrobot_sim.mapping_standin import GmappingFrame, MapperConfig, OccupancyMapper, beam_angles
from advanrobot_sim.move_base_standin import ABORTED, SUCCEEDED, MoveBaseConfig, MoveBaseCore
from advanrobot_sim.planner import GlobalPlannerConfig, PlanningError
from advanrobot_sim.se2 import PoseHistory, compose

TF_LOOKUP_S = 0.2  # [s] how long a tf lookup may wait for data


def _config_from_params(cls, ns="~", names=None):
    """Build a frozen config dataclass from private parameters; a bad type names the parameter."""
    kwargs = {}
    for name, fld in cls.__dataclass_fields__.items():
        ros_name = (names or {}).get(name, name)
        if not rospy.has_param(ns + ros_name):
            continue
        value = rospy.get_param(ns + ros_name)
        kind = type(fld.default)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise ValueError(f"parameter '{rospy.resolve_name(ns + ros_name)}' must be a {kind.__name__}, "
                             f"got {value!r}")
        kwargs[name] = value
    try:
        return cls(**kwargs).validate()
    except ValueError as e:
        raise ValueError(f"{rospy.get_name()}: {e}") from e


def _fail(message):
    rospy.logfatal(message)
    sys.exit(1)


class _Diagnostics:
    """A small /diagnostics publisher (diagnostic_updater) reporting the age of an input."""

    def __init__(self, hardware_id, name, input_name, max_age_s):
        import diagnostic_updater

        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID(hardware_id)
        self.updater.add(name, self._run)
        self._input_name = input_name
        self._max_age_s = max_age_s
        self.last_input = None
        self.extra = {}

    def _run(self, stat):
        now = rospy.Time.now()
        if self.last_input is None:
            stat.summary(DiagnosticStatus.WARN, f"no {self._input_name} received yet")
        else:
            age = (now - self.last_input).to_sec()
            level = DiagnosticStatus.OK if age <= self._max_age_s else DiagnosticStatus.WARN
            stat.summary(level, f"last {self._input_name} {age:.2f} s ago")
        for k, v in self.extra.items():
            stat.add(k, str(v))
        return stat

    def update(self):
        try:
            self.updater.update()
        except rospy.ROSException:
            if not rospy.is_shutdown():
                raise  # at shutdown the timer may still fire once after /diagnostics closed


# ====================================================================== map_server
class MapServerNode:
    """map_server stand-in: `map_server <map.yaml>`; /map, /map_metadata, static_map, change_map (as noetic's)."""

    def __init__(self, map_yaml):
        self.map_yaml = map_yaml
        self.frame_id = "map"
        self._lock = threading.Lock()
        self._grid_msg = None

    def setup(self):
        self._guard = ShutdownGuard.for_node(rospy)  # callbacks racing the shutdown stay quiet
        self.frame_id = rospy.get_param("~frame_id", "map")
        if not isinstance(self.frame_id, str) or not self.frame_id:
            raise ValueError("parameter '~frame_id' must be a non-empty frame name")
        occ = load_map(self.map_yaml)  # MapError names the file
        record = read_frame_record(self.map_yaml)
        self.map_pub = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
        self.meta_pub = rospy.Publisher("map_metadata", MapMetaData, queue_size=1, latch=True)
        self.frame_pub = rospy.Publisher(conv.SERVED_MAP_FRAME_TOPIC, PoseStamped, queue_size=1, latch=True)
        self._publish(occ, record)
        rospy.Service("static_map", GetMap, self._guard(self._on_static_map))
        rospy.Service("change_map", LoadMap, self._guard(self._on_change_map))
        rospy.loginfo("map_server stand-in: serving %s (%d x %d cells of %.3f m)", self.map_yaml, occ.width,
                      occ.height, occ.resolution)

    def _publish(self, occ, record):
        """/map, /map_metadata and (simulation only) the map frame's recorded pose in the world, one stamp."""
        msg = conv.occupancy_grid_msg(occ, self.frame_id, rospy.Time.now())
        with self._lock:
            self._grid_msg = msg
        self.frame_pub.publish(conv.map_frame_msg(record, msg.header.stamp))
        self.meta_pub.publish(msg.info)
        self.map_pub.publish(msg)

    def _on_static_map(self, _req):
        with self._lock:
            return GetMapResponse(map=self._grid_msg)

    def _on_change_map(self, req):
        """As map_server noetic's changeMapCallback: RESULT_SUCCESS, or RESULT_UNDEFINED_FAILURE for any error.

        The real node answers every failure (no such file, bad YAML, bad image) with RESULT_UNDEFINED_FAILURE
        and logs why; its response's `map` stays empty (the new map comes on /map and from static_map).
        """
        try:
            occ = load_map(req.map_url)
            record = read_frame_record(req.map_url)
        except (MapError, OSError, ValueError) as e:
            rospy.logerr("map_server stand-in: change_map failed for '%s': %s", req.map_url, e)
            return LoadMapResponse(result=LoadMapResponse.RESULT_UNDEFINED_FAILURE)
        self.map_yaml = req.map_url
        self._publish(occ, record)
        rospy.loginfo("map_server stand-in: Changed map to %s", req.map_url)
        return LoadMapResponse(result=LoadMapResponse.RESULT_SUCCESS)


def map_server_main():
    argv = rospy.myargv()[1:]
    if len(argv) != 1:
        print("usage: map_server <map.yaml>  (advanrobot_sim stand-in of map_server)", file=sys.stderr)
        sys.exit(2)
    rospy.init_node("map_server", disable_signals=True)
    install_signal_shutdown(rospy)
    node = MapServerNode(argv[0])
    try:
        node.setup()
    except (MapError, ValueError) as e:
        _fail(f"map_server stand-in: {e}")
    spin(rospy)


# ====================================================================== amcl
class _TruthFollower:
    """The ground truth a stand-in estimates from: the latest pose and stamp, and a history looked up at a scan's
    stamp. Subclasses set `_lock`, `_truth`, `_truth_stamp` and `_history` (se2.PoseHistory) in __init__."""

    TRUTH_WAIT_S = 0.2   # [s, wall] how long a scan waits for a truth that lags it

    def _on_truth(self, msg):
        with self._lock:
            self._truth = conv.pose_to_tuple(msg.pose.pose)
            self._truth_stamp = msg.header.stamp
            self._history.add(msg.header.stamp.to_sec(), self._truth)

    def _truth_at(self, stamp_s):
        """The true pose at a scan's stamp (interpolated), waiting briefly when the truth lags the scan."""
        deadline = time.monotonic() + self.TRUTH_WAIT_S
        while True:
            with self._lock:
                pose = self._history.at(stamp_s)
                latest = self._history.latest_time
            if pose is not None or latest is None or latest > stamp_s or time.monotonic() > deadline:
                return pose
            time.sleep(0.005)


def _sent_s(stamp):
    """A message's stamp [s], or now when it has none (sent just before it was received)."""
    return stamp.to_sec() if not stamp.is_zero() else rospy.Time.now().to_sec()


class AmclNode(_TruthFollower):
    """amcl stand-in: map→odom at every scan and /amcl_pose after filter updates, from /sim/ground_truth.

    As amcl_node.cpp: the map comes once from the `static_map` service (`use_map_topic: false`, amcl's
    default) or from every /map message (`use_map_topic: true`; `first_map_only` keeps the first); nothing
    is published before a map. A new map re-initialises the filter at the pose saved on the parameter
    server (`~initial_pose_*`, written every 1/save_pose_rate s), so the next scan publishes; an /initialpose
    sent after that map (or before the first map) stays in force (`_initial_pose_wins`). Scans drive
    everything: the filter updates after update_min_d / update_min_a of odometry or when forced, a
    resampling update publishes /amcl_pose (the scan's stamp) and a new map→odom, and every scan sends
    the last map→odom stamped scan + transform_tolerance.
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._history = PoseHistory()
        self._truth = None
        self._truth_stamp = None
        self._last_m2o = None   # the last map→odom computed (x, y, yaw)
        self._last_pose = None  # the last /amcl_pose published (pose, cov)
        self._pending_initial = None
        self._initial_sent_s = None  # [s] when the last /initialpose was sent (its stamp)
        self._map = None        # OccupancyMap amcl holds
        self._maps_received = 0
        self._base_to_laser = {}
        self._last_save_s = None

    def setup(self):
        self._guard = ShutdownGuard.for_node(rospy)  # callbacks racing the shutdown stay quiet
        p = rospy.get_param
        self.global_frame = p("~global_frame_id", "map")
        self.odom_frame = p("~odom_frame_id", "odom")
        self.base_frame = p("~base_frame_id", "base_footprint")
        self.tf_tolerance = float(p("~transform_tolerance", 0.1))
        self.tf_broadcast = bool(p("~tf_broadcast", True))
        self.use_map_topic = p("~use_map_topic", False)
        self.first_map_only = p("~first_map_only", False)
        self.force_after_initialpose = p("~force_update_after_initialpose", False)
        self.force_after_set_map = p("~force_update_after_set_map", False)
        for name in ("use_map_topic", "first_map_only", "force_after_initialpose", "force_after_set_map"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"parameter '~{name}' must be a bool, got {getattr(self, name)!r}")
        save_rate = float(p("~save_pose_rate", 0.5))
        self.save_period = 1.0 / save_rate if save_rate > 0 else None
        self.truth_topic = p("~ground_truth_topic", "/sim/ground_truth")
        self.particles = int(p("~particle_count", 30))
        if self.tf_tolerance < 0:
            raise ValueError("parameter '~transform_tolerance' must not be negative [s]")
        self.rule = AmclUpdateRule(float(p("~update_min_d", 0.2)), float(p("~update_min_a", math.pi / 6.0)),
                                   int(p("~resample_interval", 2)))
        seed = p("~seed", p("/simulator/seed", 0))  # the run's seed: the same run repeats
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise ValueError(f"parameter '~seed' must be an int, got {seed!r}")
        self.loc = LocalizationStandin(_config_from_params(LocalizationConfig), seed=seed)
        self.diag = _Diagnostics("amcl_standin", "amcl stand-in: localization", "/scan", 1.0)
        rospy.Timer(rospy.Duration(1.0), self._guard(lambda _e: self.diag.update()))
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.tf_pub = tf2_ros.TransformBroadcaster()
        self.pose_pub = rospy.Publisher("amcl_pose", PoseWithCovarianceStamped, queue_size=2, latch=True)
        self.cloud_pub = rospy.Publisher("particlecloud", PoseArray, queue_size=2, latch=True)
        rospy.Subscriber(self.truth_topic, Odometry, self._guard(self._on_truth), queue_size=20)
        rospy.Subscriber("scan", LaserScan, self._guard(self._on_scan), queue_size=5, buff_size=2 ** 20)
        rospy.Subscriber("initialpose", PoseWithCovarianceStamped, self._guard(self._on_initial_pose), queue_size=2)
        rospy.Subscriber("/sim/localization_offset", Pose2D, self._guard(self._on_fault_offset), queue_size=5)
        rospy.Service("global_localization", Empty, self._guard(self._on_global_localization))
        rospy.Service("request_nomotion_update", Empty, self._guard(self._on_nomotion_update))
        if self.use_map_topic:
            rospy.Subscriber("map", OccupancyGrid, self._guard(self._on_map), queue_size=1)
            rospy.loginfo("amcl stand-in: Subscribed to map topic.")
        else:
            # amcl blocks in its constructor until static_map answers; here a thread waits, so setup does not
            threading.Thread(target=self._request_map, name="amcl_request_map", daemon=True).start()

    # ------------------------------------------------------------------ map
    def _request_map(self):
        rospy.loginfo("amcl stand-in: Requesting the map...")
        proxy = rospy.ServiceProxy("static_map", GetMap)
        while not rospy.is_shutdown():
            try:
                proxy.wait_for_service(timeout=0.5)
                resp = proxy()
            except (rospy.ROSException, rospy.ServiceException):
                rospy.logwarn_throttle(10.0, "amcl stand-in: Request for map failed; trying again...")
                with contextlib.suppress(rospy.ROSInterruptException):
                    rospy.sleep(0.5)  # ROS time, as ros::Duration(0.5).sleep() in amcl
                continue
            self._handle_map(resp.map)
            return

    def _on_map(self, msg):
        if self.first_map_only and self._maps_received > 0:
            return
        self._handle_map(msg)

    def _handle_map(self, msg):
        rospy.loginfo("amcl stand-in: Received a %d X %d map @ %.3f m/pix", msg.info.width, msg.info.height,
                      msg.info.resolution)
        if msg.header.frame_id.lstrip("/") != self.global_frame:
            rospy.logwarn(f"amcl stand-in: Frame_id of map received:'{msg.header.frame_id}' doesn't match "
                          f"global_frame_id:'{self.global_frame}'. This could cause issues with reading published "
                          "topics")
        occ = conv.occupancy_map_from_msg(msg)
        saved = self._saved_pose()
        with self._lock:
            first = self._maps_received == 0
            self._map = occ
            self._maps_received += 1
            if self._initial_pose_wins(first, _sent_s(msg.header.stamp)):
                pass  # the initial pose given stays: it is (or will be, at the next scan) the filter's start
            elif saved is not None:
                # the filter starts again at the pose on the parameter server (the start pose, or the last saved)
                self._pending_initial = (saved, not first)  # the start pose keeps a localization_jump fault
            elif self._truth is not None and not first:
                self._pending_initial = (self._truth, True)
            self.rule.reinitialise()
            if self.force_after_set_map:
                self.rule.force_update = True

    def _initial_pose_wins(self, first, map_sent_s):
        """Whether an /initialpose overrides the re-initialisation at the saved pose for this map.

        amcl handles /map and /initialpose on one callback queue, in the order they arrive, and that is
        the order they were sent (a mission's change_map returns after map_server published the map,
        then it sends the pose). An /initialpose applied before a map re-initialises at the saved pose
        is lost, and one given before the first map is applied when the map comes (applyInitialPose).
        rospy runs each subscription on its own thread, so here a big /map can be handled after an
        /initialpose sent later: the stamps give the order they were sent in. Without this the stand-in
        re-initialised at a pose saved up to 1/save_pose_rate s earlier, mid-turn at a zone's end, and
        its wrong heading drew the racks into the aisle (move_base then found no plan: issue 21).
        """
        if self._initial_sent_s is None:
            return False
        return first or self._initial_sent_s >= map_sent_s

    def _saved_pose(self):
        """~initial_pose_x/y/a (set at start, or saved by this node), None when none is set."""
        if not any(rospy.has_param(f"~initial_pose_{k}") for k in ("x", "y", "a")):
            return None
        return tuple(float(rospy.get_param(f"~initial_pose_{k}", 0.0)) for k in ("x", "y", "a"))

    def _on_truth_free(self, truth):
        """Whether the true pose lies on a free cell of the map amcl holds."""
        return on_free_cell(self._map, truth)

    def _fixed_along(self, truth):
        """Whether an occupied cell of amcl's map lies straight ahead or behind within feature_range."""
        return obstacle_ahead_or_behind(self._map, truth, self.loc.config.feature_range)

    # ------------------------------------------------------------------ inputs
    def _on_scan(self, msg):
        stamp = msg.header.stamp
        if self._map is None:
            return  # as amcl: nothing before a map
        self.diag.last_input = stamp
        truth = self._truth_at(stamp.to_sec())
        odom = self._odom_to_base(stamp)
        if truth is None or odom is None:
            # amcl's message filter would hold the scan until odom→base is there; the last map→odom is sent again
            # so that listeners' buffers keep a map→odom (under load at rtf 10 they would lose it otherwise)
            self._send_tf(stamp)
            return
        with self._lock:
            if self._pending_initial is not None:
                believed, clear_jump = self._pending_initial
                self.loc.set_initial_pose(believed, truth, stamp.to_sec(), clear_jump=clear_jump)
                self._pending_initial = None
            updated, publish, (d_trans, d_rot) = self.rule.on_scan(odom)
            if updated:
                self.loc.update(d_trans, d_rot, on_map=self._on_truth_free(truth), fixed=self._fixed_along(truth))
            if publish:
                pose, cov = self.loc.estimate(truth)
                self._last_pose = (pose, cov)
                self._last_m2o = LocalizationStandin.map_to_odom(pose, odom)
        if publish:
            self.pose_pub.publish(conv.pose_with_covariance_msg(pose, cov, self.global_frame, stamp))
        if updated:
            self._publish_cloud(stamp)
        self._send_tf(stamp)
        if not publish:
            self._maybe_save_pose(stamp.to_sec())

    def _send_tf(self, stamp):
        if not self.tf_broadcast or self._last_m2o is None:
            return
        # future-dated by transform_tolerance, as amcl does, so lookups at the scan's time succeed
        self.tf_pub.sendTransform(conv.transform_msg(self._last_m2o, self.global_frame, self.odom_frame,
                                                     stamp + rospy.Duration(self.tf_tolerance)))

    def _maybe_save_pose(self, now_s):
        """savePoseToServer: the last published pose becomes ~initial_pose_* (read again on a new map)."""
        if self.save_period is None or self._last_pose is None:
            return
        if self._last_save_s is not None and 0 <= now_s - self._last_save_s < self.save_period:
            return
        self._last_save_s = now_s
        (x, y, a), cov = self._last_pose
        for name, value in (("x", x), ("y", y), ("a", a)):
            rospy.set_param(f"~initial_pose_{name}", float(value))
        for name, k in (("xx", 0), ("yy", 7), ("aa", 35)):
            rospy.set_param(f"~initial_cov_{name}", float(cov[k]))

    def _odom_to_base(self, stamp):
        """odom→base at the scan's stamp: mixing two times would put the robot's motion into map→odom."""
        try:
            t = self.tf_buffer.lookup_transform(self.odom_frame, self.base_frame, stamp, rospy.Duration(0.1))
            return conv.transform_to_tuple(t)
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException) as e:
            rospy.logwarn_throttle(5.0, f"amcl stand-in: no tf {self.odom_frame}→{self.base_frame} at the scan's "
                                        f"stamp (is the simulator running?): {e}")
            return None

    def _publish_cloud(self, stamp):
        if self.particles <= 0 or self.cloud_pub.get_num_connections() == 0 or self._last_pose is None:
            return
        pose, cov = self._last_pose
        rng = np.random.default_rng(int(stamp.to_nsec()) % (2 ** 32))
        std = np.sqrt([cov[0], cov[7], cov[35]])
        msg = PoseArray()
        msg.header.stamp, msg.header.frame_id = rospy.Time.now(), self.global_frame
        for d in rng.normal(size=(self.particles, 3)) * std:
            msg.poses.append(conv.tuple_to_pose((pose[0] + d[0], pose[1] + d[1], pose[2] + d[2])))
        self.cloud_pub.publish(msg)

    def _on_initial_pose(self, msg):
        if not msg.header.frame_id:
            rospy.logwarn("amcl stand-in: Received initial pose with empty frame_id.  You should always supply a "
                          "frame_id.")
        elif msg.header.frame_id.lstrip("/") != self.global_frame:
            rospy.logwarn(f"amcl stand-in: Ignoring initial pose in frame \"{msg.header.frame_id}\"; initial poses "
                          f"must be in the global frame, \"{self.global_frame}\"")
            return
        believed = conv.pose_to_tuple(msg.pose.pose)
        with self._lock:
            self._initial_sent_s = _sent_s(msg.header.stamp)
            self._pending_initial = (believed, True)  # applied at the next scan, at its true pose
            self.rule.reinitialise()
            if self.force_after_initialpose:
                self.rule.force_update = True
        rospy.loginfo("amcl stand-in: initial pose (%.2f, %.2f, %.2f)", *believed)

    def _on_fault_offset(self, msg):
        with self._lock:
            jump = self.loc.set_fault_offset(msg.x, msg.y, msg.theta)
            if any(jump):
                self.rule.force_update = True  # the fault shows at the next scan, moving or not
        if any(jump):
            rospy.logwarn("amcl stand-in: localization jump (%.2f m, %.2f m, %.2f rad) until the next /initialpose",
                          *jump)

    def _on_nomotion_update(self, _req):
        with self._lock:
            self.rule.force_update = True
        return EmptyResponse()

    def _on_global_localization(self, _req):
        with self._lock:
            if self._truth is not None:
                self._pending_initial = (self._truth, True)
                self.rule.reinitialise()
        return EmptyResponse()


def amcl_main():
    rospy.init_node("amcl", disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    node = AmclNode()
    try:
        node.setup()
    except ValueError as e:
        _fail(f"amcl stand-in: {e}")
    spin(rospy)


# ====================================================================== move_base
class MoveBaseNode:
    """move_base stand-in: MoveBaseAction server `move_base`, move_base_simple/goal, cmd_vel (to the twist_mux)."""

    def __init__(self):
        self._lock = threading.Lock()
        self.core = None
        self._last_scan_s = None
        self._base_to_laser = {}
        self._velocity = None  # (v, w) from /odom

    def setup(self):
        self._guard = ShutdownGuard.for_node(rospy)  # callbacks racing the shutdown stay quiet
        p = rospy.get_param
        self.global_frame = p("~global_frame", "map")
        self.base_frame = p("~robot_base_frame", "base_footprint")
        self.scan_period = 1.0 / float(p("~obstacle_update_rate", 5.0))
        self.tf_timeout = float(p("~transform_tolerance", 0.5))
        # GlobalPlanner reads its parameters from ~GlobalPlanner/ (planners.yaml's namespace on the robot)
        self.core = MoveBaseCore(_config_from_params(MoveBaseConfig), _config_from_params(CostmapConfig),
                                 _config_from_params(FollowerConfig),
                                 _config_from_params(GlobalPlannerConfig, ns="~GlobalPlanner/"))
        self.diag = _Diagnostics("move_base_standin", "move_base stand-in: navigation", "/scan", 1.0)
        rospy.Timer(rospy.Duration(1.0), self._guard(lambda _e: self.diag.update()))
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.cmd_pub = rospy.Publisher("cmd_vel", Twist, queue_size=2)
        self.plan_pubs = [rospy.Publisher("~GlobalPlanner/plan", Path, queue_size=1, latch=True),
                          rospy.Publisher("~NavfnROS/plan", Path, queue_size=1, latch=True)]
        self.goal_pub = rospy.Publisher("~current_goal", PoseStamped, queue_size=1, latch=True)
        self.action_goal_pub = rospy.Publisher("move_base/goal", MoveBaseActionGoal, queue_size=1)
        self.server = actionlib.SimpleActionServer("move_base", MoveBaseAction, execute_cb=self._guard(self._execute),
                                                   auto_start=False)
        self._server_started = False
        stop_action_status_at_shutdown(rospy, self.server)
        rospy.Subscriber("map", OccupancyGrid, self._guard(self._on_map), queue_size=1)
        rospy.Subscriber("scan", LaserScan, self._guard(self._on_scan), queue_size=1)
        rospy.Subscriber("odom", Odometry, self._guard(self._on_odom), queue_size=1)
        rospy.Subscriber("move_base_simple/goal", PoseStamped, self._guard(self._on_simple_goal), queue_size=1)
        rospy.Service("~make_plan", GetPlan, self._guard(self._on_make_plan))
        rospy.Service("~clear_costmaps", Empty, self._guard(self._on_clear))
        rospy.loginfo("move_base stand-in: waiting for the map on /map before accepting goals")

    def _start_server_once(self):
        """The action server comes up with the first map, as in move_base.

        The real move_base builds its global costmap before it starts the action server, and the
        static layer blocks until /map arrives; a client's wait_for_server therefore also waits for
        the map (with gmapping, for the first map update).
        """
        with self._lock:
            if self._server_started:
                return
            self._server_started = True
        self.server.start()
        rospy.loginfo("move_base stand-in: map received, accepting goals")

    # --------------------------------------------------------------- inputs
    def _on_map(self, msg):
        occ = conv.occupancy_map_from_msg(msg)
        try:
            with self._lock:
                self.core.set_map(occ)
        except ValueError as e:
            rospy.logerr_throttle(10.0, f"move_base stand-in: map refused: {e}")
            return
        self._start_server_once()

    def _on_odom(self, msg):
        self._velocity = (msg.twist.twist.linear.x, msg.twist.twist.angular.z)

    def _lookup(self, target, source, stamp):
        t = self.tf_buffer.lookup_transform(target, source, stamp, rospy.Duration(self.tf_timeout))
        return conv.transform_to_tuple(t)

    def _on_scan(self, msg):
        now_s = msg.header.stamp.to_sec()
        if self._last_scan_s is not None and 0 <= now_s - self._last_scan_s < self.scan_period:
            return
        self._last_scan_s = now_s
        self.diag.last_input = msg.header.stamp
        try:
            robot = self._lookup(self.global_frame, self.base_frame, msg.header.stamp)
            if msg.header.frame_id not in self._base_to_laser:  # a static transform: look it up once
                self._base_to_laser[msg.header.frame_id] = self._lookup(self.base_frame, msg.header.frame_id,
                                                                        rospy.Time(0))
        except (tf2_ros.LookupException, tf2_ros.ExtrapolationException, tf2_ros.ConnectivityException) as e:
            rospy.logwarn_throttle(5.0, f"move_base stand-in: scan dropped, no tf at its stamp: {e}")
            return
        laser = compose(robot, self._base_to_laser[msg.header.frame_id])
        with self._lock:
            self.core.on_scan(robot, laser, msg.ranges, msg.angle_min, msg.angle_increment, msg.range_max)

    def _on_simple_goal(self, msg):
        # like move_base: the simple goal is sent to our own action server
        action_goal = MoveBaseActionGoal()
        action_goal.header.stamp = rospy.Time.now()
        action_goal.goal.target_pose = msg
        self.action_goal_pub.publish(action_goal)

    def _on_clear(self, _req):
        with self._lock:
            self.core.clear_costmaps()
        return EmptyResponse()

    def _on_make_plan(self, req):
        try:
            goal = self._goal_in_map(req.goal)
            start = (self._goal_in_map(req.start)[:2] if req.start.header.frame_id
                     else self._robot_pose()[:2])
            with self._lock:
                points = self.core.make_plan(start, goal[:2])
        except (PlanningError, ValueError, tf2_ros.TransformException) as e:
            rospy.logwarn(f"move_base stand-in: make_plan failed: {e}")
            return GetPlanResponse()
        return GetPlanResponse(plan=conv.path_msg(points, goal[2], self.global_frame, rospy.Time.now()))

    # --------------------------------------------------------------- goals
    def _goal_in_map(self, pose_stamped):
        """(x, y, yaw) of a PoseStamped in the global frame; raises ValueError for a bad quaternion.

        As move_base's goalToGlobalFrame: the transform at the goal's own stamp (0: the latest), with
        no waiting; raises tf2_ros.TransformException when there is none.
        """
        if not conv.quaternion_is_valid(pose_stamped.pose.orientation):
            raise ValueError("Aborting on goal because it was sent with an invalid quaternion")
        frame = pose_stamped.header.frame_id.lstrip("/") or self.global_frame
        p = conv.pose_to_tuple(pose_stamped.pose)
        if frame == self.global_frame:
            return p
        t = conv.transform_to_tuple(self.tf_buffer.lookup_transform(self.global_frame, frame,
                                                                    pose_stamped.header.stamp))
        return compose(t, p)

    def _robot_pose(self):
        return self._lookup(self.global_frame, self.base_frame, rospy.Time(0))

    def _stop(self):
        self.cmd_pub.publish(Twist())

    def _start(self, goal):
        """Accept a goal: returns an abort message or ''.

        Only an invalid quaternion is refused at once. A goal that cannot be transformed is kept in its
        own frame, as move_base does, and its planning fails until the recovery behaviours give up.
        """
        plannable = True
        try:
            target = self._goal_in_map(goal.target_pose)
        except ValueError as e:
            return str(e)
        except tf2_ros.TransformException as e:
            rospy.logwarn(f"move_base stand-in: Failed to transform the goal pose from "
                          f"{goal.target_pose.header.frame_id} into the {self.global_frame} frame: {e}")
            target, plannable = conv.pose_to_tuple(goal.target_pose.pose), False
        now_s = rospy.Time.now().to_sec()
        ps = PoseStamped()
        ps.header.stamp, ps.header.frame_id = rospy.Time.now(), self.global_frame
        ps.pose = conv.tuple_to_pose(target)
        self.goal_pub.publish(ps)
        self._goal_yaw = target[2]
        with self._lock:
            self.core.start_goal(target, now_s, plannable=plannable)
        return ""

    def _execute(self, goal):
        rate = rospy.Rate(self.core.config.controller_frequency)
        message = self._start(goal)
        if message:
            rospy.logwarn(f"move_base stand-in: {message}")
            self.server.set_aborted(MoveBaseResult(), message)
            return
        last_s = rospy.Time.now().to_sec()
        last_pose_s = last_s
        while not rospy.is_shutdown():
            if self.server.is_preempt_requested():
                if self.server.is_new_goal_available():
                    goal = self.server.accept_new_goal()  # the old goal is reported PREEMPTED
                    message = self._start(goal)
                    if message:
                        self._stop()
                        rospy.logwarn(f"move_base stand-in: {message}")
                        self.server.set_aborted(MoveBaseResult(), message)
                        return
                    continue
                with self._lock:
                    self.core.cancel()
                self._stop()
                self.server.set_preempted(MoveBaseResult(), "goal cancelled")
                return
            now_s = rospy.Time.now().to_sec()
            dt = max(now_s - last_s, 1e-3)
            last_s = now_s
            try:
                robot = self._robot_pose()
                last_pose_s = now_s
            except tf2_ros.TransformException as e:
                self._stop()
                if now_s - last_pose_s > 15.0:  # like move_base's controller_patience
                    with self._lock:
                        self.core.cancel()
                    self.server.set_aborted(MoveBaseResult(), f"no robot pose ({self.global_frame}→"
                                                             f"{self.base_frame}) for 15 s: {e}")
                    return
                rospy.logwarn_throttle(5.0, f"move_base stand-in: waiting for the robot pose: {e}")
                self._sleep(rate)
                continue
            with self._lock:
                res = self.core.step(robot, now_s, dt, self._velocity)
            if res.new_plan is not None:
                path = conv.path_msg(res.new_plan, self._goal_yaw, self.global_frame, rospy.Time.now())
                for pub in self.plan_pubs:
                    pub.publish(path)
            fb = MoveBaseFeedback()
            fb.base_position.header.stamp, fb.base_position.header.frame_id = rospy.Time.now(), self.global_frame
            fb.base_position.pose = conv.tuple_to_pose(robot)
            self.server.publish_feedback(fb)
            if res.status == SUCCEEDED:
                self._stop()
                self.server.set_succeeded(MoveBaseResult(), res.message)
                return
            if res.status == ABORTED:
                self._stop()
                rospy.logwarn(f"move_base stand-in: {res.message}")
                self.server.set_aborted(MoveBaseResult(), res.message)
                return
            cmd = Twist()
            cmd.linear.x, cmd.angular.z = res.cmd
            self.cmd_pub.publish(cmd)
            self._sleep(rate)
        self._stop()

    @staticmethod
    def _sleep(rate):
        with contextlib.suppress(rospy.ROSTimeMovedBackwardsException):
            rate.sleep()


def move_base_main():
    rospy.init_node("move_base", disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    node = MoveBaseNode()
    try:
        node.setup()
    except ValueError as e:
        _fail(f"move_base stand-in: {e}")
    spin(rospy)


# ====================================================================== slam_gmapping
class SlamGmappingNode(_TruthFollower):
    """gmapping stand-in: /map from /scan at the true pose, in gmapping's map frame (the odom frame at the first used
    scan); map→odom (identity until then), dynamic_map. The rules are mapping_standin's."""

    TRUTH_WAIT_S = 0.5
    # gmapping's parameter names for the snake_case fields of MapperConfig
    PARAM_NAMES = (("max_range", "maxRange"), ("max_urange", "maxUrange"), ("linear_update", "linearUpdate"),
                   ("angular_update", "angularUpdate"), ("temporal_update", "temporalUpdate"))

    def __init__(self):
        self._lock = threading.Lock()
        self._truth = None
        self._truth_stamp = None
        self._base_to_laser = {}
        self._map_msg = None
        self._history = PoseHistory()
        self.frame = GmappingFrame()

    def setup(self):
        self._guard = ShutdownGuard.for_node(rospy)  # callbacks racing the shutdown stay quiet
        p = rospy.get_param
        self.map_frame = p("~map_frame", "map")
        self.odom_frame = p("~odom_frame", "odom")
        self.base_frame = p("~base_frame", "base_link")
        self.truth_topic = p("~ground_truth_topic", "/sim/ground_truth")
        interval = float(p("~map_update_interval", 5.0))
        tf_period = float(p("~transform_publish_period", 0.05))
        self.tf_delay = float(p("~tf_delay", tf_period))
        if interval <= 0:
            raise ValueError("parameter '~map_update_interval' must be positive [s]")
        if tf_period < 0 or self.tf_delay < 0:
            raise ValueError("parameters '~transform_publish_period' and '~tf_delay' must not be negative [s]")
        self.mapper = OccupancyMapper(_config_from_params(MapperConfig, names=dict(self.PARAM_NAMES)), interval)
        self.diag = _Diagnostics("slam_gmapping_standin", "slam_gmapping stand-in: mapping", "/scan", 1.0)
        rospy.Timer(rospy.Duration(1.0), self._guard(lambda _e: self.diag.update()))
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.tf_pub = tf2_ros.TransformBroadcaster()
        self._last_tf_stamp = None
        self.map_pub = rospy.Publisher("map", OccupancyGrid, queue_size=1, latch=True)
        self.meta_pub = rospy.Publisher("map_metadata", MapMetaData, queue_size=1, latch=True)
        self.frame_pub = rospy.Publisher(conv.MAPPING_FRAME_TOPIC, PoseStamped, queue_size=1, latch=True)
        rospy.Subscriber(self.truth_topic, Odometry, self._guard(self._on_truth), queue_size=5)
        rospy.Subscriber("scan", LaserScan, self._guard(self._on_scan), queue_size=1, buff_size=2 ** 20)
        rospy.Service("dynamic_map", GetMap, self._guard(self._on_dynamic_map))
        if tf_period > 0:   # slam_gmapping publishes map→odom from the start (the identity before the first scan)
            rospy.Timer(rospy.Duration(tf_period), self._guard(self._publish_tf))

    def _lookup(self, target, source, stamp):
        try:
            return conv.transform_to_tuple(self.tf_buffer.lookup_transform(target, source, stamp,
                                                                           rospy.Duration(TF_LOOKUP_S)))
        except tf2_ros.TransformException as e:
            rospy.logwarn_throttle(5.0, f"slam_gmapping stand-in: no tf {target}→{source}: {e}; scan skipped")
            return None

    def _on_scan(self, msg):
        truth = self._truth_at(msg.header.stamp.to_sec())
        if truth is None:
            rospy.logwarn_throttle(5.0, f"slam_gmapping stand-in: no {self.truth_topic} at the scan's stamp; "
                                        "scan ignored")
            return
        self.diag.last_input = msg.header.stamp
        frame = msg.header.frame_id
        if frame not in self._base_to_laser:
            base_to_laser = self._lookup(self.base_frame, frame, rospy.Time(0))
            if base_to_laser is None:
                return
            self._base_to_laser[frame] = base_to_laser
        if not self.frame.fixed:   # gmapping's initMapper: the particles start at the laser's odom pose
            odom = self._lookup(self.odom_frame, self.base_frame, msg.header.stamp)
            if odom is None:
                return
            with self._lock:
                self.frame.fix(truth, odom)
            # simulation only: map_saver records it beside the map (map_io.write_frame_record)
            self.frame_pub.publish(conv.map_frame_msg(self.frame.map_in_world, msg.header.stamp))
            rospy.loginfo("slam_gmapping stand-in: map frame = the odom frame now (robot at %.2f, %.2f, %.2f in it)",
                          *odom)
        laser = compose(self.frame.robot_in_map(truth), self._base_to_laser[frame])
        stamp_s = msg.header.stamp.to_sec()
        if not self.mapper.wants_scan(laser, stamp_s):
            return
        angles = beam_angles(msg.angle_min, msg.angle_increment, len(msg.ranges))
        self.mapper.update(laser, angles, msg.ranges, stamp_s, msg.range_min, msg.range_max)
        if self.mapper.map_due(stamp_s):
            self._publish_map()

    def _publish_map(self):
        msg = conv.occupancy_grid_msg(self.mapper.to_map(), self.map_frame, rospy.Time.now())
        msg.info.map_load_time = rospy.Time()   # slam_gmapping never sets it
        with self._lock:
            self._map_msg = msg
        self.meta_pub.publish(msg.info)
        self.map_pub.publish(msg)

    def _publish_tf(self, _event):
        with self._lock:
            truth, stamp, fixed = self._truth, self._truth_stamp, self.frame.fixed
        m2o = (0.0, 0.0, 0.0)
        if fixed and truth is not None:
            try:
                odom = conv.transform_to_tuple(self.tf_buffer.lookup_transform(self.odom_frame, self.base_frame,
                                                                               stamp))
            except tf2_ros.TransformException:
                try:
                    odom = conv.transform_to_tuple(self.tf_buffer.lookup_transform(self.odom_frame, self.base_frame,
                                                                                   rospy.Time(0)))
                except tf2_ros.TransformException as e:
                    rospy.logwarn_throttle(5.0, f"slam_gmapping stand-in: no tf {self.odom_frame}→{self.base_frame}:"
                                                f" {e}")
                    return
            with self._lock:
                m2o = self.frame.map_to_odom(truth, odom)
        out_stamp = rospy.Time.now() + rospy.Duration(self.tf_delay)
        if self._last_tf_stamp is not None and out_stamp <= self._last_tf_stamp:
            return  # the timer ran faster than /clock advanced: a repeated stamp makes tf2 complain
        self._last_tf_stamp = out_stamp
        self.tf_pub.sendTransform(conv.transform_msg(m2o, self.map_frame, self.odom_frame, out_stamp))

    def _on_dynamic_map(self, _req):
        with self._lock:
            if self._map_msg is None:
                return None  # like gmapping before the first map: the call fails
            return GetMapResponse(map=self._map_msg)


def slam_gmapping_main():
    rospy.init_node("slam_gmapping", disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    node = SlamGmappingNode()
    try:
        node.setup()
    except ValueError as e:
        _fail(f"slam_gmapping stand-in: {e}")
    spin(rospy)


# ====================================================================== map_saver
def map_saver_main():
    """`map_saver -f <basename>`: waits for one /map, writes <basename>.pgm/.yaml as map_saver does, exits 0."""
    parser = argparse.ArgumentParser(prog="map_saver", description="map_saver stand-in of advanrobot_sim")
    parser.add_argument("-f", dest="basename", default="map", help="output base name (default: map)")
    parser.add_argument("--occ", type=int, default=65, help="occupied threshold 0..100 (default 65)")
    parser.add_argument("--free", type=int, default=25, help="free threshold 0..100 (default 25)")
    parser.add_argument("--timeout", type=float, default=30.0, help="wall seconds to wait for /map (default 30)")
    args = parser.parse_args(rospy.myargv()[1:])
    if not 0 <= args.free < args.occ <= 100:
        parser.error("thresholds must satisfy 0 <= --free < --occ <= 100")
    rospy.init_node("map_saver", anonymous=True, disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    got = threading.Event()
    holder = {}

    def on_map(msg):
        holder["map"] = msg
        got.set()

    sub = rospy.Subscriber("map", OccupancyGrid, on_map, queue_size=1)
    # simulation only: the mapping stand-in's frame in the world, recorded beside the map for the simulator
    frames = []
    frame_sub = rospy.Subscriber(conv.MAPPING_FRAME_TOPIC, PoseStamped, frames.append, queue_size=1)
    deadline = time.monotonic() + args.timeout
    # short waits, not one: a Ctrl-C (rospy's shutdown) must end the wait at once, as it ends map_saver's
    while not got.wait(0.05) and not rospy.is_shutdown() and time.monotonic() < deadline:
        pass
    if rospy.is_shutdown() and not got.is_set():
        rospy.loginfo("map_saver stand-in: interrupted before a map arrived; nothing written")
        sys.exit(0)
    if not got.is_set():
        rospy.logfatal(f"map_saver stand-in: no map on {sub.resolved_name} within {args.timeout} s "
                       "(is map_server or slam_gmapping running?)")
        sys.exit(1)
    sub.unregister()
    published = {t for t, _ in rospy.get_published_topics()} if not frames else set()
    if conv.MAPPING_FRAME_TOPIC in published:   # a mapping stand-in runs: its latched frame comes on connection
        end = time.monotonic() + 5.0
        while not frames and time.monotonic() < end and not rospy.is_shutdown():
            time.sleep(0.02)
    frame_sub.unregister()
    occ = conv.occupancy_map_from_msg(holder["map"])
    import numpy as np

    grid = np.asarray(occ.grid)
    occ.grid = np.where(grid < 0, -1, np.where(grid >= args.occ, 100, np.where(grid <= args.free, 0, 50)))
    try:
        path = save_map(occ, args.basename)
        # map_saver.cpp's own YAML: `image:` is the -f argument + ".pgm" as given (an absolute path when -f is
        # one; relative to the working directory otherwise), no `mode`
        with open(path, "w") as f:
            f.write(f"image: {args.basename}.pgm\nresolution: {occ.resolution:f}\n"
                    f"origin: [{occ.origin[0]:f}, {occ.origin[1]:f}, {occ.origin[2]:f}]\n"
                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n")
        record = conv.map_frame_from_msg(frames[-1]) if frames else None
        if record is not None:
            write_frame_record(args.basename, record)
    except (MapError, OSError) as e:
        rospy.logfatal(f"map_saver stand-in: cannot write '{args.basename}': {e}")
        sys.exit(1)
    rospy.loginfo(f"map_saver stand-in: wrote {path} ({occ.width} x {occ.height} cells of {occ.resolution} m)")
    sys.exit(0)
