"""ROS wrapper of the simulator core: parameters, publishers, /cmd_vel, the fault service, the paced loop.

The node is its own clock: it publishes /clock from the fixed-step loop, paced to ~rtf times real
time, so every other node runs on /use_sim_time. Everything it publishes comes out of one
Simulator.step (simulator.py); this module only converts and publishes.
"""
from __future__ import annotations

import sys
import threading

import diagnostic_updater
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Pose2D, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, CameraInfo, Image, LaserScan

from advanrobot_common.shutdown import ShutdownGuard, StopRequest, wake_registration_at_shutdown
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_msgs.msg import TagReadArray
from advanrobot_msgs.srv import InjectFault, InjectFaultResponse
from advanrobot_sim import conversions as conv
from advanrobot_sim.robot_model import RobotModel
from advanrobot_sim.sim_clock import Pacer, RtfMeter
from advanrobot_sim.simulator import SimConfig, Simulator, build_rfid
from advanrobot_sim.world import load_world

CAMERA_FRAME = "camera_color_optical_frame"
BATTERY_PERIOD_S = 0.5   # /battery_state period [s of sim time]


class SimNode:
    """Holds the core and the ROS handles; `setup()` builds everything or raises with the reason."""

    def __init__(self):
        self.core = None
        self._lock = threading.Lock()
        self._pubs = {}
        self._tf = None
        self._updater = None
        self._health = []
        self._meter = RtfMeter()
        self._pacer = None

    def setup(self):
        """Read and validate the parameters, load world, robot and RFID model; raise ValueError/OSError on failure."""
        config = SimConfig.from_params(rospy.get_param("~", {}))
        world = load_world(config.world)
        robot = RobotModel.from_yaml(config.robot)
        readers = list(config.readers) or robot.readers
        try:
            rfid = build_rfid(world, robot, readers, config.rfid, config.seed)
        except ImportError as e:
            raise ValueError(f"the RFID model (advanrobot_sim.rfid_model) cannot be loaded: {e}") from e
        self.core = Simulator(world, robot, config, rfid=rfid)
        for _req, result in self.core.fault_log:
            if not result.success:
                raise ValueError(f"parameter ~faults: {result.message}")
            rospy.loginfo("simulator: fault at start: %s", result.message)
        self._pacer = Pacer(config.rtf)

        self._pubs = {
            "clock": rospy.Publisher("/clock", Clock, queue_size=10),
            "odom": rospy.Publisher("/odom", Odometry, queue_size=10),
            "truth": rospy.Publisher("/sim/ground_truth", Odometry, queue_size=10),
            "scan": rospy.Publisher("/scan", LaserScan, queue_size=10),
            "image": rospy.Publisher("/camera/color/image_raw", Image, queue_size=2),
            "info": rospy.Publisher("/camera/color/camera_info", CameraInfo, queue_size=2),
            "battery": rospy.Publisher("/battery_state", BatteryState, queue_size=2),
            "reads": rospy.Publisher("/rfid/reads", TagReadArray, queue_size=50),
            # latched: the offset reaches a subscriber that connects late (rospy's registration race)
            "offset": rospy.Publisher("/sim/localization_offset", Pose2D, queue_size=5, latch=True),
        }
        offset = self.core.faults.localization_offset  # a localization_jump among ~faults, or none
        self._pubs["offset"].publish(conv.pose2d_msg(offset.x, offset.y, offset.yaw))
        self._tf = tf2_ros.TransformBroadcaster()
        self._static_tf = tf2_ros.StaticTransformBroadcaster()
        self._static_tf.sendTransform(conv.static_transforms(robot))
        self._updater = diagnostic_updater.Updater()
        self._updater.setHardwareID(f"advanrobot_sim:{world.name}")
        self._health = self.core.health(config.rtf, 0.0)
        for name, *_ in self._health:
            self._updater.add(name, self._diagnostic_task(name))
        rospy.Subscriber("/cmd_vel", Twist, self._on_cmd_vel, queue_size=5)
        rospy.Service("sim/inject_fault", InjectFault, self._on_inject_fault)
        rospy.loginfo("simulator: world '%s' (%s), %d items, %d readers, rtf %g, step %g s, seed %d, start %s",
                      world.name, world.source, len(world.items), len(readers), config.rtf, config.step_s,
                      config.seed, list(self.core.start))

    # ------------------------------------------------------------------ callbacks
    def _on_cmd_vel(self, msg):
        linear, angular = conv.command_from_twist(msg)
        with self._lock:
            accepted = self.core.set_command(linear, angular)
        if not accepted:
            rospy.logwarn_throttle(5.0, "simulator: ignored a /cmd_vel with non-finite values")

    def _on_inject_fault(self, req):
        request = conv.fault_request(req)
        with self._lock:
            result = self.core.inject_fault(request)
            offset = self.core.faults.localization_offset
        if result.localization_changed:
            self._pubs["offset"].publish(conv.pose2d_msg(offset.x, offset.y, offset.yaw))
        (rospy.loginfo if result.success else rospy.logwarn)("simulator: inject_fault %s: %s", request.fault,
                                                              result.message)
        self._updater.force_update()
        return InjectFaultResponse(success=result.success, message=result.message)

    def _diagnostic_task(self, name):
        def run(stat):
            for n, level, message, values in self._health:
                if n == name:
                    stat.summary(level, message)
                    for k, v in values.items():
                        stat.add(k, v)
            return stat
        return run

    # ------------------------------------------------------------------ loop
    def spin(self, stop):
        """The paced loop, until `stop` (a StopRequest) is requested or rospy shuts down (`rosnode kill`).

        A shutdown from another thread closes the topics under this loop: the publish that meets it ends the loop.
        """
        guard = ShutdownGuard.for_node(rospy)
        try:
            self._loop(stop)
        except rospy.ROSException:
            if not guard.shutting_down():
                raise

    def _loop(self, stop):
        core, cfg = self.core, self.core.config
        next_diag_s = 0.0
        next_battery_s = 0.0
        collisions_logged = 0
        while not (stop.requested or rospy.is_shutdown()):
            want_images = self._pubs["image"].get_num_connections() > 0
            with self._lock:
                out = core.step(want_images=want_images)
            t = out.t_s
            self._pubs["clock"].publish(conv.clock_msg(t))
            self._tf.sendTransform(conv.planar_transform("odom", "base_footprint", out.odom.x, out.odom.y,
                                                         out.odom.yaw, t))
            self._pubs["odom"].publish(conv.odometry_msg(out.odom, t, "odom", "base_footprint"))
            self._pubs["truth"].publish(conv.odometry_msg(out.truth, t, "map", "base_footprint",
                                                          pose_var=(0.0, 0.0, 0.0), twist_var=(0.0, 0.0)))
            for stamp_s, ranges in out.scans:
                self._pubs["scan"].publish(conv.scan_msg(ranges, stamp_s, cfg.laser))
            for stamp_s, img, _payload in out.images:
                self._pubs["image"].publish(conv.image_msg(img, stamp_s, CAMERA_FRAME))
                self._pubs["info"].publish(conv.camera_info_msg(cfg.camera, stamp_s, CAMERA_FRAME))
            for reads in out.reads.values():
                self._pubs["reads"].publish(conv.reads_msg(reads, t))
            if t >= next_battery_s:
                self._pubs["battery"].publish(conv.battery_msg(out.battery, t))
                next_battery_s = t + BATTERY_PERIOD_S
            if out.collided and core.base.collisions - collisions_logged > 0:
                rospy.logwarn_throttle(2.0, "simulator: collision: the base stopped before an obstacle at "
                                       f"({out.truth.x:.2f}, {out.truth.y:.2f}); {core.base.collisions} stops so far")
                collisions_logged = core.base.collisions
            self._meter.add(t)
            if t >= next_diag_s:
                with self._lock:
                    self._health = core.health(cfg.rtf, self._meter.rtf())
                self._updater.force_update()
                next_diag_s = t + cfg.diagnostic_period_s
            self._pacer.wait(t)


def main(argv=None):
    # The loop publishes from this thread: rospy's own handlers would close the connections inside the signal
    # handler, possibly while this thread holds a connection's lock (a deadlock until SIGKILL). These only note
    # the signal; the loop ends at its next step and rospy is shut down below, outside any publish.
    stop = StopRequest().install()
    rospy.init_node("simulator", argv=argv, disable_signals=True)
    wake_registration_at_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    node = SimNode()
    try:
        node.setup()
    except (ValueError, OSError) as e:
        rospy.logfatal("simulator: cannot start: %s", e)
        sys.exit(1)
    node.spin(stop)
    level = max((h[1] for h in node._health), default=DiagnosticStatus.OK)
    rospy.loginfo("simulator: stopped at t=%.2f s (last health level %d)", node.core.t_s, level)
    rospy.signal_shutdown(stop.reason or "simulator stopped")
