"""Message ↔ domain conversions of the goal profiler (the one place that knows both)."""

from geometry_msgs.msg import Point, PoseStamped, Quaternion
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from advanrobot_common import geometry
from advanrobot_common.geometry import yaw_from_quaternion
from goal_profiler.recorder import Kind

# rviz / web view colours per waypoint kind (r, g, b)
_KIND_COLOURS = {
    Kind.START: (0.1, 0.8, 0.1), Kind.END: (0.8, 0.1, 0.1), Kind.DWELL: (1.0, 0.6, 0.0),
    Kind.TURN: (0.2, 0.4, 1.0), Kind.DISTANCE: (0.6, 0.6, 0.6), Kind.MANUAL: (0.8, 0.2, 0.8),
}


def quaternion_from_yaw(yaw):
    """geometry_msgs/Quaternion of the heading `yaw` [rad]."""
    return Quaternion(*geometry.quaternion_from_yaw(yaw))


def transform_to_pose(transform_stamped):
    """geometry_msgs/TransformStamped → (x, y, yaw) [m, m, rad]; a degenerate rotation means yaw 0."""
    return geometry.planar_pose_from_transform(transform_stamped.transform)


def pose_to_xyyaw(pose):
    """geometry_msgs/Pose → (x, y, yaw); an unset (zero) quaternion means yaw 0."""
    return pose.position.x, pose.position.y, yaw_from_quaternion(pose.orientation, default=0.0)


def waypoints_to_path(waypoints, frame_id, stamp):
    path = Path()
    path.header.frame_id = frame_id
    path.header.stamp = stamp
    for w in waypoints:
        p = PoseStamped()
        p.header = path.header
        p.pose.position.x, p.pose.position.y = w.x, w.y
        p.pose.orientation = quaternion_from_yaw(w.yaw)
        path.poses.append(p)
    return path


def waypoints_to_markers(waypoints, frame_id, stamp):
    """Arrows (heading) and spheres (kind colour) linked by a line strip, after a DELETEALL."""
    markers = MarkerArray()
    clear = Marker(action=Marker.DELETEALL)
    clear.header.frame_id = frame_id
    markers.markers.append(clear)

    def base(ns, marker_id, marker_type):
        m = Marker(ns=ns, id=marker_id, type=marker_type, action=Marker.ADD)
        m.header.frame_id = frame_id
        m.header.stamp = stamp
        m.pose.orientation.w = 1.0
        return m

    if len(waypoints) >= 2:
        line = base("goal_profiler/route", 0, Marker.LINE_STRIP)
        line.scale.x = 0.03
        line.color = ColorRGBA(0.2, 0.6, 1.0, 0.8)
        line.points = [Point(w.x, w.y, 0.05) for w in waypoints]
        markers.markers.append(line)
    for i, w in enumerate(waypoints):
        r, g, b = _KIND_COLOURS[w.kind]
        sphere = base("goal_profiler/points", i, Marker.SPHERE)
        sphere.pose.position = Point(w.x, w.y, 0.05)
        sphere.scale.x = sphere.scale.y = sphere.scale.z = 0.15
        sphere.color = ColorRGBA(r, g, b, 0.9)
        arrow = base("goal_profiler/headings", i, Marker.ARROW)
        arrow.pose.position = Point(w.x, w.y, 0.05)
        arrow.pose.orientation = quaternion_from_yaw(w.yaw)
        arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.35, 0.05, 0.05
        arrow.color = ColorRGBA(r, g, b, 0.9)
        markers.markers.extend([sphere, arrow])
    return markers
