"""Message ↔ domain conversions of the goal dispatcher (the one place that knows both)."""
import math

from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped, Quaternion
from move_base_msgs.msg import MoveBaseGoal

from advanrobot_common import geometry
from advanrobot_common.geometry import yaw_from_quaternion
from advanrobot_msgs.msg import DispatchWaypointsFeedback, DispatchWaypointsResult, NavControlState
from goal_dispatcher.dispatcher import GoalOutcome, Waypoint


def quaternion_from_yaw(yaw):
    """geometry_msgs/Quaternion of the heading `yaw` [rad]."""
    return Quaternion(*geometry.quaternion_from_yaw(yaw))


def pose_to_waypoint(pose):
    """geometry_msgs/Pose → (Waypoint, orientation_was_set). An unset (zero) quaternion gives yaw 0."""
    yaw = yaw_from_quaternion(pose.orientation)
    finite_q = all(math.isfinite(v) for v in (pose.orientation.x, pose.orientation.y,
                                              pose.orientation.z, pose.orientation.w))
    if yaw is None:
        return Waypoint(pose.position.x, pose.position.y, 0.0 if finite_q else math.nan), False
    return Waypoint(pose.position.x, pose.position.y, yaw), True


def transform_to_robot_pose(transform):
    """geometry_msgs/Transform map→robot → (x [m], y [m], yaw [rad]); yaw None for a degenerate rotation."""
    return geometry.planar_pose_from_transform(transform, default_yaw=None)


def waypoint_to_move_base_goal(waypoint, frame_id, stamp):
    pose = PoseStamped()
    pose.header.frame_id = frame_id
    pose.header.stamp = stamp
    pose.pose.position.x = waypoint.x
    pose.pose.position.y = waypoint.y
    pose.pose.orientation = quaternion_from_yaw(waypoint.yaw)
    return MoveBaseGoal(target_pose=pose)


_OUTCOMES = {
    GoalStatus.SUCCEEDED: GoalOutcome.SUCCEEDED,
    GoalStatus.ABORTED: GoalOutcome.ABORTED,
    GoalStatus.REJECTED: GoalOutcome.REJECTED,
    GoalStatus.PREEMPTED: GoalOutcome.PREEMPTED,
    GoalStatus.RECALLED: GoalOutcome.PREEMPTED,
}


def outcome_from_status(status):
    """actionlib terminal state → GoalOutcome (anything unexpected counts as LOST)."""
    return _OUTCOMES.get(status, GoalOutcome.LOST)


def nav_state_pauses(msg):
    """True when the RFID-driven control asks navigation to stop (TWIST); JOURNEY and DISABLED resume."""
    return msg.state == NavControlState.TWIST


def progress_to_feedback(progress):
    return DispatchWaypointsFeedback(index=max(progress.index, 0), reached=progress.reached, passed=progress.passed,
                                     skipped=progress.skipped, remaining=progress.remaining, eta=progress.eta_s,
                                     paused=progress.paused)


def summary_to_result(summary):
    return DispatchWaypointsResult(total=summary.total, reached=summary.reached, passed=summary.passed,
                                   skipped=summary.skipped, skipped_indices=list(summary.skipped_indices),
                                   passed_indices=list(summary.passed_indices), duration=summary.duration_s,
                                   paused_time=summary.paused_time_s, message=summary.message)
