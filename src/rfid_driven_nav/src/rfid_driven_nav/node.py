"""The ROS wrapper of the RFID-driven navigation control: parameters, topics, services, timers.

All decisions are in control.NavControl, the twist in twist.TwistGenerator and the live inventory in
store.InventoryStore; this module only moves data between them and ROS. Callbacks run in rospy's
threads, so one lock serialises every call into the logic.
"""
import datetime
import os
import sys
import threading
import time
import warnings

import diagnostic_updater
import rospy
import tf2_ros
from diagnostic_msgs.msg import DiagnosticStatus
from dynamic_reconfigure.server import Server as ReconfigureServer
from geometry_msgs.msg import Twist
from std_msgs.msg import String
from std_srvs.srv import SetBool, SetBoolResponse, Trigger, TriggerResponse

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_msgs.msg import NavControlState, TagReadArray
from rfid_driven_nav import conversions
from rfid_driven_nav.auto import AutoThresholds
from rfid_driven_nav.config import ConfigError, NavConfig
from rfid_driven_nav.control import NavControl, NavState
from rfid_driven_nav.reconfigure import RECONFIGURABLE, config_type
from rfid_driven_nav.store import InventoryStore, StoreError
from rfid_driven_nav.twist import TwistGenerator


def read_config():
    """Every parameter of NavConfig from the private namespace (defaults where unset), validated."""
    values = {}
    for name in NavConfig.names():
        if rospy.has_param("~" + name):
            values[name] = rospy.get_param("~" + name)
    return NavConfig.from_mapping(values)


def default_store_dir():
    return os.path.join(os.environ.get("ROS_HOME", os.path.expanduser("~/.ros")), "rfid_driven_nav")


INACTIVE_REASON = "idle: no inventory in progress (~activate false); the base is never moved"


class RfidNavNode:
    """rfid_driven_nav: /rfid/reads in; /rfid_nav/state, /rfid_nav/cmd_vel (twist), /diagnostics, the store out."""

    def __init__(self, config):
        self._config = config
        self._lock = threading.RLock()
        self._control = None
        self._twist = TwistGenerator(config.twist_amplitude_rad, config.twist_angular_speed_rad_s)
        self._twist_start_s = 0.0
        # threshold_mode auto: th_twist / th_journey set per zone from the measured density (auto.py)
        self._auto = AutoThresholds(config) if config.threshold_mode == "auto" else None
        self._store = None
        self._zone = config.zone
        # Two switches: `enabled` is the configuration (A or B/C; ~enable, the operator's settings), `active` says
        # an inventory is in progress (~activate, the mission manager per zone). The control decides only when
        # both hold, so a robot standing idle among tagged goods never twists, and a mission never turns
        # configuration A into C by enabling the control for its zones.
        self._enabled = config.enabled
        self._active = config.start_active
        self._pose = None  # (x, y, yaw) in map_frame, None while tf is missing
        self._store_errors = 0
        self._reads_since_diag = 0
        self._last_diag_s = None
        self._timers = []

    # --- setup ----------------------------------------------------------------------------------------
    def setup(self, timeout_s=30.0):
        """Open the store and connect to ROS; returns False (after logging why) when it cannot start.

        Under /use_sim_time it waits up to `timeout_s` (wall) for the first /clock: the safeguards time
        the stop from the start, and a clock jumping from 0 would end the first TWIST at once.
        """
        deadline = time.monotonic() + timeout_s
        if rospy.get_time() == 0.0:
            rospy.loginfo("rfid_driven_nav: /use_sim_time is true; waiting up to %g s for the first /clock", timeout_s)
        while rospy.get_time() == 0.0 and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        now_s = rospy.get_time()
        if now_s == 0.0:
            rospy.logfatal(f"rfid_driven_nav: no /clock within {timeout_s} s while /use_sim_time is true; "
                           "start the simulator (or the bag player with --clock) first")
            return False
        try:
            self._open_store()
        except StoreError as exc:
            rospy.logfatal("rfid_driven_nav: %s", exc)
            return False
        self._control = NavControl(self._config, now_s)
        self._control.set_enabled(self._enabled and self._active, now_s, self._disabled_reason())
        # Synchronous publishing (queue_size=None): the decision leaves in the reads callback itself, without a
        # hop through rospy's publisher thread (decision latency, README "Measured").
        with warnings.catch_warnings():  # rospy warns about queue_size=None, which is meant here
            warnings.simplefilter("ignore", SyntaxWarning)
            self._state_pub = rospy.Publisher("/rfid_nav/state", NavControlState, queue_size=None, tcp_nodelay=True)
        self._cmd_pub = rospy.Publisher("/rfid_nav/cmd_vel", Twist, queue_size=10)  # to the twist_mux
        self._store_pub = rospy.Publisher("~store_path", String, queue_size=1, latch=True)
        self._store_pub.publish(String(self._store.path))
        self._tf_buffer = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer)
        self._diagnostics = diagnostic_updater.Updater()
        self._diagnostics.setHardwareID("rfid_driven_nav")
        self._diagnostics.add("RFID-driven navigation control", self._diagnose)
        rospy.Service("~enable", SetBool, self._on_enable)
        rospy.Service("~activate", SetBool, self._on_activate)
        rospy.Service("~reset", Trigger, self._on_reset)
        self._reconfigure = ReconfigureServer(config_type(self._config), self._on_reconfigure)
        cfg = self._config
        guard = ShutdownGuard.for_node(rospy)  # callbacks racing the shutdown (topics closed) stay quiet
        self._timers = [
            rospy.Timer(rospy.Duration(1.0 / cfg.control_rate_hz), guard(self._on_control_tick)),
            rospy.Timer(rospy.Duration(1.0 / cfg.state_rate_hz), guard(self._on_state_tick)),
            rospy.Timer(rospy.Duration(1.0 / cfg.pose_rate_hz), guard(self._on_pose_tick)),
            rospy.Timer(rospy.Duration(1.0), guard(lambda _event: self._diagnostics.update())),
        ]
        # Unbounded queue: dropping a batch would lose inventory data; lag shows on /diagnostics instead.
        rospy.Subscriber("/rfid/reads", TagReadArray, guard(self._on_reads), queue_size=None, buff_size=2 ** 22,
                         tcp_nodelay=True)
        self._publish_state(now_s)
        rospy.loginfo("rfid_driven_nav: %s, th_twist=%g th_journey=%g items/s, T=%g s, twisting %s; store %s",
                      self._control.state.name, cfg.th_twist, cfg.th_journey, cfg.window_s,
                      "on" if cfg.twist_enabled else "off", self._store.path)
        return True

    def _open_store(self):
        directory = self._config.store_dir or default_store_dir()
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
        path = os.path.join(directory, f"inventory-{stamp}.sqlite")
        store = InventoryStore(path, task_id=self._config.task_id, zone=self._zone,
                               flush_s=self._config.store_flush_s).open()
        if self._store is not None:
            self._store.close()
        self._store = store

    def shutdown(self):
        for timer in self._timers:
            timer.shutdown()
        with self._lock:
            if self._control is not None and self._control.state == NavState.TWIST:
                self._cmd_pub.publish(conversions.twist_msg())
            if self._store is not None:
                self._store.close()

    # --- callbacks ------------------------------------------------------------------------------------
    def _on_reads(self, msg):
        reads = conversions.reads_from_msg(msg)
        with self._lock:
            now_s = rospy.get_time()
            new_reads, change = self._control.process(reads, now_s, conversions.stamp_s(msg.header.stamp))
            self._reads_since_diag += len(reads)
            if change is not None:
                self._on_change(change, now_s)
            pose = self._pose
            try:
                self._store.record([(read, pose) for read in new_reads], reads)
            except StoreError as exc:
                self._store_errors += 1
                rospy.logerr_throttle(10.0, f"rfid_driven_nav: {exc}")

    def _on_change(self, change, now_s):
        """Publish the new state at once, start or stop the twist; the goal dispatcher reacts to the state."""
        self._publish_state(now_s)
        if change.state == NavState.TWIST:
            self._twist_start_s = now_s
            if not self._config.twist_enabled:
                self._cmd_pub.publish(conversions.twist_msg())  # configuration B: just stop
        elif change.previous == NavState.TWIST:
            self._cmd_pub.publish(conversions.twist_msg())  # leave TWIST standing still; move_base takes over
        rospy.loginfo("rfid_driven_nav: %s -> %s: %s", change.previous.name, change.state.name, change.reason)

    def _on_control_tick(self, event):
        del event
        with self._lock:
            now_s = rospy.get_time()
            change = self._control.tick(now_s)
            if change is not None:
                self._on_change(change, now_s)
            if self._auto is not None:
                self._apply_auto(now_s)
            if self._control.state == NavState.TWIST and self._config.twist_enabled:
                dt_s = 1.0 / self._config.control_rate_hz
                omega = self._twist.angular_velocity(now_s - self._twist_start_s, dt_s)
                self._cmd_pub.publish(conversions.twist_msg(omega))

    def _apply_auto(self, now_s):
        """threshold_mode auto: feed the measurement, give the control the pair it chose (auto.py)."""
        x_m, y_m = (self._pose[0], self._pose[1]) if self._pose is not None else (float("nan"), float("nan"))
        th_twist, th_journey = self._auto.observe(now_s, x_m, y_m, self._control.inventory_size,
                                                  self._control.state == NavState.TWIST)
        current = self._control.config
        if (th_twist, th_journey) == (current.th_twist, current.th_journey):
            return
        change = self._control.reconfigure(current.replace(th_twist=th_twist, th_journey=th_journey), now_s)
        rospy.loginfo_throttle(10.0, f"rfid_driven_nav: auto thresholds th_twist={th_twist:.3g} "
                                     f"th_journey={th_journey:.3g} items/s ({self._auto.estimate()})")
        if change is not None:
            self._on_change(change, now_s)

    def _on_state_tick(self, event):
        del event
        with self._lock:
            self._publish_state(rospy.get_time())
            try:
                self._store.record([], [])  # writes batched counts once store_flush_s has passed
            except StoreError as exc:
                self._store_errors += 1
                rospy.logerr_throttle(10.0, f"rfid_driven_nav: {exc}")

    def _publish_state(self, now_s):
        self._state_pub.publish(conversions.state_to_msg(self._control.status(now_s), rospy.Time.from_sec(now_s)))

    def _on_pose_tick(self, event):
        del event
        cfg = self._config
        try:
            transform = self._tf_buffer.lookup_transform(cfg.map_frame, cfg.base_frame, rospy.Time(0))
            pose = conversions.pose_from_transform(transform)
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as exc:
            pose = None
            rospy.logwarn_throttle(30.0, f"rfid_driven_nav: no tf {cfg.map_frame} -> {cfg.base_frame} ({exc}); "
                                         "first sightings are stored with an unknown pose (NaN) until it appears")
        with self._lock:
            self._pose = pose

    def _on_enable(self, request):
        """The configuration switch (A vs B/C): the control decides when enabled and an inventory is active."""
        with self._lock:
            self._enabled = bool(request.data)
            state = self._apply_switches(rospy.get_time())
        return SetBoolResponse(success=True, message=f"state {state}")

    def _on_activate(self, request):
        """An inventory starts (true: the mission manager entering a zone) or ends (false: idle, crossing)."""
        with self._lock:
            self._active = bool(request.data)
            state = self._apply_switches(rospy.get_time())
        return SetBoolResponse(success=True, message=f"state {state}")

    def _apply_switches(self, now_s):
        """Enables the control when both switches hold; returns the state's name."""
        decide = self._enabled and self._active
        if decide:
            self._zone = rospy.get_param("~zone", self._zone)
            self._store.zone = self._zone
        change = self._control.set_enabled(decide, now_s, self._disabled_reason())
        if change is not None:
            self._on_change(change, now_s)
        return self._control.state.name

    def _disabled_reason(self):
        return INACTIVE_REASON if self._enabled else "control disabled (configuration A: ~enable false)"

    def _on_reset(self, request):
        del request
        with self._lock:
            now_s = rospy.get_time()
            self._zone = rospy.get_param("~zone", self._zone)
            try:
                self._open_store()
            except StoreError as exc:
                rospy.logerr(f"rfid_driven_nav: ~reset refused, the previous inventory continues: {exc}")
                return TriggerResponse(success=False, message=str(exc))
            if self._auto is not None:  # a new zone: measure again, the fixed pair applies until then
                self._auto.reset()
                self._control.reconfigure(self._config, now_s)
            change = self._control.reset(now_s)
            self._on_change(change, now_s)
            self._store_pub.publish(String(self._store.path))
            return TriggerResponse(success=True, message=self._store.path)

    def _on_reconfigure(self, values, level):
        """dynamic_reconfigure callback: apply a valid set, or refuse it whole and return the old values."""
        del level
        with self._lock:
            changes = {name: values[name] for name, _kind, _descr in RECONFIGURABLE if name in values}
            try:
                config = self._config.replace(**changes)
            except ConfigError as exc:
                rospy.logerr(f"rfid_driven_nav: reconfigure refused, old values kept: {exc}")
                for name, _kind, _descr in RECONFIGURABLE:
                    values[name] = getattr(self._config, name)
                return values
            was_twisting = self._control.state == NavState.TWIST and self._config.twist_enabled
            self._config = config
            for name in changes:
                values[name] = getattr(config, name)  # floats stay floats on the parameter server
            self._twist = TwistGenerator(config.twist_amplitude_rad, config.twist_angular_speed_rad_s)
            now_s = rospy.get_time()
            control_config = config
            if self._auto is not None:  # th_twist / th_journey are the pair before calibration; keep the auto pair
                self._auto.reconfigure(config)
                if self._auto.calibrated:
                    current = self._control.config
                    control_config = config.replace(th_twist=current.th_twist, th_journey=current.th_journey)
            change = self._control.reconfigure(control_config, now_s)
            if change is not None:
                self._on_change(change, now_s)
            elif was_twisting and not config.twist_enabled:
                self._cmd_pub.publish(conversions.twist_msg())
            return values

    def _diagnose(self, stat):
        with self._lock:
            now_s = rospy.get_time()
            status = self._control.status(now_s)
            elapsed_s = None if self._last_diag_s is None else now_s - self._last_diag_s
            reads_per_s = self._reads_since_diag / elapsed_s if elapsed_s else 0.0
            self._reads_since_diag = 0
            self._last_diag_s = now_s
            store_errors, store_path = self._store_errors, self._store.path
        if store_errors:
            stat.summary(DiagnosticStatus.ERROR, f"{store_errors} store write errors; see the log")
        elif status.watchdog_tripped:
            stat.summary(DiagnosticStatus.WARN, f"no reads for {status.no_reads_for_s:.1f} s: are the readers "
                                                "running and publishing /rfid/reads? navigation is not held")
        else:
            stat.summary(DiagnosticStatus.OK, f"{status.state.name}: {status.reason}")
        stat.add("state", status.state.name)
        stat.add("reason", status.reason)
        stat.add("reads per second", f"{reads_per_s:.1f}")
        stat.add("new-read rate R [items/s]", f"{status.rate_items_s:.3f}")
        stat.add("inventory size", str(status.inventory_size))
        stat.add("total reads", str(status.total_reads))
        stat.add("no reads for [s]", f"{status.no_reads_for_s:.1f}")
        stat.add("twist held off after max_twist_s", str(status.twist_held_off))
        stat.add("late / stale / unstamped / clamped new reads",
                 f"{status.late_new_reads} / {status.stale_new_reads} / {status.unstamped_reads} / "
                 f"{status.clamped_reads}")
        stat.add("threshold mode", self._config.threshold_mode)
        if self._auto is not None:
            estimate = self._auto.estimate()
            stat.add("auto: calibrated", str(estimate.calibrated))
            stat.add("auto: new ids per metre [items/m]", f"{estimate.density_items_m:.1f}")
            stat.add("auto: journey speed [m/s]", f"{estimate.journey_speed_m_s:.3f}")
            stat.add("auto: fraction of time in TWIST", f"{estimate.paused_fraction:.2f}")
            stat.add("auto: distance in zone [m]", f"{estimate.distance_m:.2f}")
        stat.add("pose known", str(self._pose is not None))
        stat.add("store", store_path)
        return stat


def main(argv=None):
    """Entry point of nodes/rfid_driven_nav; returns the exit code."""
    # rospy runs each subscriber, timer and service in its own thread; a shorter GIL switch interval than
    # the 5 ms default keeps a timer or the store commit from delaying a decision by a whole interval.
    sys.setswitchinterval(0.0005)
    rospy.init_node("rfid_driven_nav", argv=argv if argv is not None else sys.argv, disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    try:
        config = read_config()
    except ConfigError as exc:
        rospy.logfatal(f"rfid_driven_nav: {exc}; fix it in config/rfid_driven_nav.yaml or on the command line")
        return 2
    node = RfidNavNode(config)
    if not node.setup():
        return 1
    rospy.on_shutdown(node.shutdown)
    spin(rospy)
    return 0
