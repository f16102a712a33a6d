"""ROS wrapper of the task manager: the `task_manager` action, battery and e-stop watch, status topic,
scheduler, inventory recording into SQLite and one bag per inventory task.

The logic is in machine.py (state machine), db.py (history), scheduler.py and bag.py; this module wires them
to ROS. The action uses actionlib's ActionServer (not the simple one) so that a goal arriving while a task runs
is rejected with outcome REFUSED instead of preempting the running task.
"""
import dataclasses
import json
import os
import sqlite3
import subprocess
import sys
import threading
import time

import actionlib
import diagnostic_updater
import rosgraph
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Bool, String

from advanrobot_common.shutdown import ShutdownGuard, install_signal_shutdown, spin, stop_action_status_at_shutdown
from advanrobot_common.subscriptions import SubscriptionRepair
from advanrobot_msgs.msg import (
    MissionAction,
    MissionGoal,
    RecognitionAction,
    RecognitionGoal,
    TagReadArray,
    TaskAction,
    TaskFeedback,
    TaskResult,
)
from task_manager import conversions, status
from task_manager.bag import BagError, BagRecorder
from task_manager.config import ConfigError, TaskManagerConfig
from task_manager.db import TaskDatabase
from task_manager.machine import CANCELLING, INVENTORY_TYPES, TaskMachine
from task_manager.scheduler import ScheduleEntry, WeeklyScheduler, skip_reason

USER_CANCEL = "cancelled by the user"
_DONE = (GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.PREEMPTED, GoalStatus.REJECTED, GoalStatus.RECALLED,
         GoalStatus.LOST)


@dataclasses.dataclass
class TaskRequest:
    type: str
    start_zone: str
    zones: list
    requested_by: str


class TaskManagerNode:
    def __init__(self, cfg):
        self.cfg = cfg
        self.machine = TaskMachine(cfg.low_battery_fraction)
        self.db = None
        self.odometer = conversions.Odometer()
        self._lock = threading.RLock()      # guards the machine and the current task fields
        self._zone = ""
        self._diagnostics = {}
        self._goal_handle = None

    # ---- setup
    def setup(self, timeout_s):
        try:
            os.makedirs(os.path.dirname(self.cfg.db_path), exist_ok=True)
            self.db = TaskDatabase(self.cfg.db_path)
        except (OSError, sqlite3.Error) as err:
            rospy.logfatal(f"task_manager: cannot open the task database {self.cfg.db_path}: {err}; check ~db_path")
            return False
        for task_id in self.db.recover_interrupted():
            rospy.logwarn(f"task_manager: task {task_id} was cut short by a restart; recorded as INTERRUPTED")
        if self.cfg.schedule:
            self.db.replace_schedules([(e.weekday, e.time, e.start_zone, e.zones) for e in self.cfg.schedule], "param")
        self.scheduler = WeeklyScheduler(self._schedule_entries(), self.cfg.timezone)
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.mission = actionlib.SimpleActionClient("mission", MissionAction)
        self.recognition = actionlib.SimpleActionClient("recognition", RecognitionAction)
        self.status_pub = rospy.Publisher("/task_manager/summary", String, queue_size=1, latch=True)
        rospy.Subscriber("/battery_state", BatteryState, self._on_battery, queue_size=5)
        rospy.Subscriber("/emergency_stop", Bool, self._on_estop, queue_size=5)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diagnostics, queue_size=20)
        rospy.Subscriber("/rfid/reads", TagReadArray, self._on_reads, queue_size=100)
        rospy.Subscriber("/odom", Odometry, self._on_odom, queue_size=20)
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID("task_manager")
        self.updater.add("task manager", self._diagnose_self)
        self.server = actionlib.ActionServer("task_manager", TaskAction, self._on_goal, self._on_cancel,
                                             auto_start=False)
        self.server.start()
        stop_action_status_at_shutdown(rospy, self.server)
        self._last_schedule_check = None   # set at the first tick: under sim time the clock may not run yet
        rospy.Timer(rospy.Duration(self.cfg.status_period_s), ShutdownGuard.for_node(rospy)(self._on_status_timer))
        rospy.loginfo(f"task_manager: database {self.cfg.db_path}, bags in {self.cfg.bag_dir}, "
                      f"{len(self.scheduler.entries)} schedule entries")
        return True

    # ---- watched topics
    def _on_battery(self, msg):
        with self._lock:
            reason = self.machine.on_battery(conversions.battery_fraction(msg))
        if reason:
            rospy.logwarn(f"task_manager: cancelling task {self.machine.task_id}: {reason}")

    def _on_estop(self, msg):
        with self._lock:
            reason = self.machine.on_estop(msg.data)
        if reason:
            rospy.logwarn(f"task_manager: cancelling task {self.machine.task_id}: {reason}")

    def _on_diagnostics(self, msg):
        entries = conversions.diagnostic_entries(msg, rospy.get_time())
        with self._lock:
            self._diagnostics.update(entries)

    def _on_odom(self, msg):
        self.odometer.update(msg.pose.pose.position.x, msg.pose.pose.position.y)

    def _robot_pose(self):
        try:
            return conversions.transform_to_pose2d(self.tf_buffer.lookup_transform("map", "base_footprint",
                                                                                   rospy.Time(0)))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as err:
            rospy.logwarn_throttle(10.0, f"task_manager: no map->base_footprint pose for the reads ({err}); "
                                         "rows are stored without a pose; is localization running?")
            return None

    def _on_reads(self, msg):
        with self._lock:
            task_id, task_type, zone = self.machine.task_id, self.machine.task_type, self._zone
        if task_id is None or task_type not in INVENTORY_TYPES or not msg.reads:
            return
        try:
            self.db.add_reads(task_id, conversions.reads_to_rows(msg), self._robot_pose(), zone)
        except sqlite3.Error as err:
            rospy.logerr_throttle(10.0, f"task_manager: cannot store reads of task {task_id}: {err}")

    # ---- status, diagnostics, schedule
    def _diagnose_self(self, stat):
        snap = self.machine.snapshot()
        level = DiagnosticStatus.OK
        if snap["emergency_stop"] or snap["battery_low"]:
            level = DiagnosticStatus.WARN
        stat.summary(level, f"{snap['state']} {snap['task_type'] or ''}".strip())
        for key, value in snap.items():
            stat.add(key, str(value))
        return stat

    def _on_status_timer(self, _event):
        now = rospy.get_time()
        with self._lock:
            snapshot = self.machine.snapshot()
            diags = status.diagnostics_summary(self._diagnostics)
            task_id = self.machine.task_id
        self.status_pub.publish(String(data=status.status_json(now, snapshot, diags, self.scheduler.next_due(now))))
        self.updater.update()
        if task_id is not None:
            self.db.touch(task_id, now, distance=self.odometer.distance - self._task_d0)
        self._check_schedule(now)

    def _schedule_entries(self):
        return [ScheduleEntry(s["id"], s["weekday"], s["time"], s["start_zone"], tuple(s["zones"]))
                for s in self.db.schedules()]

    def _check_schedule(self, now):
        # the interface adds and removes rows of `schedules` while we run: read them at every check
        try:
            self.scheduler.entries = self._schedule_entries()
        except sqlite3.Error as err:
            rospy.logwarn_throttle(60, f"task_manager: cannot read the schedules, keeping the last ones: {err}")
        previous, self._last_schedule_check = self._last_schedule_check, now
        if previous is None or now < previous:   # first tick, or the clock went back (simulation restarted)
            return
        for due_s, entry in self.scheduler.due(previous, now):
            with self._lock:
                reason = skip_reason(self.machine)
                request = TaskRequest("INVENTORY", entry.start_zone, list(entry.zones), f"schedule {entry.id}")
                if not reason:
                    decision = self.machine.request("INVENTORY")
                    reason = "" if decision.accepted else decision.reason
            if reason:
                rospy.logwarn(f"task_manager: scheduled mission {entry.id} ({entry.time}, {list(entry.zones)}) "
                              f"skipped: {reason}")
                self.db.record_schedule_run(entry.id, due_s, "SKIPPED", reason)
                continue
            task_id = self._begin(request)
            self.db.record_schedule_run(entry.id, due_s, "STARTED", "", task_id)
            threading.Thread(target=self._run, args=(request, task_id, None), daemon=True).start()

    # ---- the action
    def _on_goal(self, handle):
        goal = handle.get_goal()
        name = conversions.type_name(goal.type)
        request = TaskRequest(name or str(goal.type), goal.start_zone, list(goal.zones), goal.requested_by)
        with self._lock:
            decision = self.machine.request(name) if name else None
            if decision is None or not decision.accepted:
                reason = decision.reason if decision else f"unknown task type {goal.type}"
                refused_id = self.db.create_task(request.type, request.start_zone, request.zones,
                                                 request.requested_by, rospy.get_time(), status="REFUSED",
                                                 result=reason, wall_start_s=time.time())
                rospy.logwarn(f"task_manager: {request.type} refused: {reason}")
                handle.set_rejected(TaskResult(task_id=refused_id, outcome="REFUSED", message=reason), reason)
                return
            task_id = self._begin(request)
            self._goal_handle = handle
        handle.set_accepted(f"task {task_id}")
        threading.Thread(target=self._run, args=(request, task_id, handle), daemon=True).start()

    def _on_cancel(self, handle):
        with self._lock:
            if handle is self._goal_handle or (self._goal_handle is not None and
                                               handle.get_goal_id().id == self._goal_handle.get_goal_id().id):
                self.machine.cancel(USER_CANCEL)

    def _begin(self, request):
        """Records the accepted task (machine already RUNNING) and returns its id."""
        now = rospy.get_time()
        # the wall-clock time with it: reports date the task's ROS (sim) times by it
        task_id = self.db.create_task(request.type, request.start_zone, request.zones, request.requested_by, now,
                                      wall_start_s=time.time())
        self.machine.started(task_id)
        self._zone = request.start_zone
        self._task_d0 = self.odometer.distance
        rospy.loginfo(f"task_manager: task {task_id} {request.type} {request.zones} started")
        return task_id

    def _feedback(self, handle, message=None, progress=None, items=None):
        with self._lock:
            self.machine.on_progress(progress=progress, items=items, message=message)
            snap = self.machine.snapshot()
        if handle is not None:
            handle.publish_feedback(TaskFeedback(state=snap["state"], progress=snap["progress"], items=snap["items"],
                                                 message=snap["message"]))

    def _cancelling(self):
        with self._lock:
            return self.machine.state == CANCELLING or rospy.is_shutdown()

    def _run(self, request, task_id, handle):
        t0 = rospy.get_time()
        bag = None
        if request.type in INVENTORY_TYPES:
            bag = BagRecorder(self.cfg.bag_cmd)
            try:
                path = bag.start(os.path.join(self.cfg.bag_dir, f"task_{task_id:05d}_{request.type.lower()}.bag"))
                self.db.touch(task_id, t0, bag=path)
                self._wait_for_recorder(bag)
            except BagError as err:
                rospy.logerr(f"task_manager: task {task_id}: {err}")
                bag = None
        try:
            succeeded, message = getattr(self, "_run_" + request.type.lower())(request, task_id, handle)
        except Exception as err:  # a bug in one task must not leave the machine RUNNING forever
            rospy.logerr(f"task_manager: task {task_id} crashed: {err!r}")
            succeeded, message = False, f"internal error: {err!r}"
        bag_file = bag.stop() if bag is not None else ""
        end = rospy.get_time()
        with self._lock:
            outcome, reason = self.machine.outcome(succeeded, message)
            if outcome == "CANCELLED" and self.machine.cancel_reason == USER_CANCEL and (
                    request.type in ("MANUAL_INVENTORY", "TELEOP") or (request.type == "RECOGNITION" and succeeded)):
                # the operator ends these tasks by cancelling them; a recognition finished so still saves its zone
                outcome, reason = "SUCCEEDED", "finished by the operator"
                message = f"{reason}: {message}" if request.type == "RECOGNITION" else message
            if outcome == "CANCELLED" and message:
                reason = f"{reason} ({message})"
            self.machine.finish()
            self._goal_handle = None
        items = self.db.item_count(task_id)
        distance = self.odometer.distance - self._task_d0
        result_text = reason if outcome != "SUCCEEDED" else (message or reason)
        self.db.finish_task(task_id, outcome, result_text, end, distance, items=items, bag=bag_file)
        rospy.loginfo(f"task_manager: task {task_id} {request.type} {outcome}: {result_text}")
        if handle is None:
            return
        result = TaskResult(task_id=task_id, outcome=outcome, message=result_text, items=items, duration=end - t0,
                            distance=distance, bag_file=bag_file)
        if outcome == "SUCCEEDED":
            handle.set_succeeded(result, result_text)
        elif outcome == "CANCELLED":
            if handle.get_goal_status().status in (GoalStatus.PREEMPTING, GoalStatus.RECALLING):
                handle.set_canceled(result, result_text)
            else:
                handle.set_aborted(result, result_text)
        else:
            handle.set_aborted(result, result_text)

    def _wait_for_recorder(self, bag):
        """The mission starts once the recorder listens to /rfid/reads, so the bag holds the task's first reads."""
        master = rosgraph.Master(rospy.get_name())
        wanted = "/" + bag.node_name
        deadline = time.monotonic() + self.cfg.server_timeout_s
        while time.monotonic() < deadline and bag.running():
            try:
                _pubs, subs, _srvs = master.getSystemState()
            except (OSError, rosgraph.MasterError) as err:
                rospy.logwarn(f"task_manager: cannot ask the master about the bag recorder: {err}")
                return
            if any(topic == "/rfid/reads" and wanted in nodes for topic, nodes in subs):
                return
            time.sleep(0.05)
        rospy.logwarn(f"task_manager: bag recorder {wanted} not subscribed to /rfid/reads after "
                      f"{self.cfg.server_timeout_s} s (running: {bag.running()}); the first reads may miss the bag")

    # ---- task types (each returns (succeeded, message))
    def _wait_for_server(self, client):
        """Wait up to ~server_timeout_s of wall time: a ROS-time timeout shrinks by the real-time factor in a
        simulation (10 s of sim time at 10x is 1 s), too short for a loaded machine to connect."""
        deadline = time.monotonic() + self.cfg.server_timeout_s
        while not client.wait_for_server(rospy.Duration(0.1)):
            if time.monotonic() > deadline or rospy.is_shutdown():
                return False
        return True

    def _follow(self, client, name, goal, handle, on_feedback=None):
        if not self._wait_for_server(client):
            return None, (f"{name} action server not available after {self.cfg.server_timeout_s:g} s; "
                          "is the mission manager running?")
        client.send_goal(goal, feedback_cb=on_feedback)
        cancelled = False
        while not client.wait_for_result(rospy.Duration(0.1)):
            if self._cancelling() and not cancelled:
                client.cancel_goal()
                cancelled = True
        return client.get_state(), client.get_result()

    def _run_inventory(self, request, task_id, handle):
        def on_feedback(fb):
            with self._lock:
                self._zone = fb.zone
            self._feedback(handle, f"{fb.stage} {fb.zone} ({fb.zone_index + 1}/{fb.zone_count})",
                           conversions.mission_progress(fb), self.db.item_count(task_id))

        state, result = self._follow(self.mission, "mission",
                                     MissionGoal(start_zone=request.start_zone, zones=request.zones), handle,
                                     on_feedback)
        if state is None:
            return False, result
        if result is not None and result.zones:
            # what each zone found, as the mission computed it (inventory_assessment.zone_result): every tool
            # reading this database shows the same numbers
            self.db.save_task_zones(task_id, conversions.task_zone_rows(result))
        message = result.message if result else ""
        return state == GoalStatus.SUCCEEDED, message

    def _run_recognition(self, request, task_id, handle):
        zones = request.zones or [request.start_zone]
        done = []
        for i, zone in enumerate(zones):
            if self._cancelling():
                break
            with self._lock:
                self._zone = zone
            self._feedback(handle, f"recognition of {zone}", i / len(zones))
            state, result = self._follow(self.recognition, "recognition", RecognitionGoal(zone=zone), handle)
            if state is None:
                return False, result
            if result is None or not result.success:
                return False, f"recognition of {zone} failed: {result.message if result else 'no result'}"
            done.append(f"{zone}: {result.waypoints} waypoints")
            if state == GoalStatus.PREEMPTED:   # finished by the operator: this zone is saved, the rest not run
                break
        left = zones[len(done):]
        return bool(done), "; ".join(done) + (f"; not recognised: {left}" if left else "")

    def _wait_for_cancel(self, handle, what):
        while not self._cancelling():
            self._feedback(handle, what)
            rospy.sleep(0.2)
        return True, what

    def _run_manual_inventory(self, request, task_id, handle):
        return self._wait_for_cancel(handle, "manual inventory: the operator drives, RFID recorded")

    def _run_teleop(self, request, task_id, handle):
        return self._wait_for_cancel(handle, "teleoperation")

    def _power(self, command, what):
        if self.cfg.sim or not self.cfg.allow_power_commands:
            why = "simulation" if self.cfg.sim else "~allow_power_commands is false"
            return True, f"{what} recorded, not executed ({why})"
        try:
            subprocess.Popen(list(command), stdin=subprocess.DEVNULL)
        except OSError as err:
            return False, f"{what}: cannot run {' '.join(command)}: {err}; check ~{what.lower()}_cmd"
        return True, f"{what}: {' '.join(command)} started"

    def _run_halt(self, request, task_id, handle):
        return self._power(self.cfg.halt_cmd, "HALT")

    def _run_reboot(self, request, task_id, handle):
        return self._power(self.cfg.reboot_cmd, "REBOOT")

    def _run_diagnose(self, request, task_id, handle):
        with self._lock:
            summary = status.diagnostics_summary(self._diagnostics)
        return True, json.dumps(summary, sort_keys=True)


def main():
    rospy.init_node("task_manager", disable_signals=True)
    install_signal_shutdown(rospy)
    SubscriptionRepair.for_node(rospy).start()
    ros_home = os.environ.get("ROS_HOME", os.path.expanduser("~/.ros"))
    try:
        cfg = TaskManagerConfig.from_params(lambda name, default: rospy.get_param("~" + name, default), ros_home)
    except ConfigError as err:
        rospy.logfatal(f"task_manager: {err}")
        sys.exit(2)
    node = TaskManagerNode(cfg)
    if not node.setup(timeout_s=cfg.server_timeout_s):
        sys.exit(1)
    spin(rospy)
