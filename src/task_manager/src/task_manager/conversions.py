"""Message <-> domain conversions of the task manager (the only module that knows both)."""
import math

from advanrobot_common import geometry
from advanrobot_common.odometry import Odometer  # noqa: F401 (the node's distance counter)

TYPE_NAMES = ("RECOGNITION", "INVENTORY", "MANUAL_INVENTORY", "TELEOP", "HALT", "REBOOT", "DIAGNOSE")


def type_name(code):
    """advanrobot_msgs/TaskGoal type code -> name; None for an unknown code."""
    return TYPE_NAMES[code] if 0 <= code < len(TYPE_NAMES) else None


def reads_to_rows(msg):
    """TagReadArray -> [(epc, stamp [s], antenna_frame, rssi [dBm])]."""
    return [(r.epc.upper(), r.stamp.to_sec(), r.antenna_frame, float(r.rssi)) for r in msg.reads]


def transform_to_pose2d(transform):
    """geometry_msgs/TransformStamped -> (x [m], y [m], yaw [rad])."""
    return geometry.planar_pose_from_transform(transform.transform)


def battery_fraction(msg):
    """sensor_msgs/BatteryState.percentage is 0..1 (NaN when unknown); some drivers send 0..100."""
    value = float(msg.percentage)
    if math.isfinite(value) and value > 1.0:
        value /= 100.0
    return value


def diagnostic_entries(msg, stamp_s):
    """DiagnosticArray -> {name: (level, message, stamp [s])}."""
    return {s.name: (int(s.level), s.message, stamp_s) for s in msg.status}


def mission_progress(feedback):
    """MissionFeedback -> fraction of the mission done, counting zones and waypoints in the current zone."""
    if feedback.zone_count == 0:
        return 0.0
    within = feedback.waypoints_done / feedback.waypoints_total if feedback.waypoints_total else 0.0
    if feedback.stage == "DONE":
        return 1.0
    return (feedback.zone_index + min(within, 1.0)) / feedback.zone_count



def task_zone_rows(mission_result):
    """The rows of the task database's task_zones table from an advanrobot_msgs/MissionResult:
    [(zone, selected, status, epcs, filter_json)] in mission order."""
    return [(z.zone, z.selected, z.status, list(z.epcs), z.filter_spec or "{}") for z in mission_result.zones]
