"""Message ↔ domain conversions of the goal profiler (the one place that knows both)."""
import math

from geometry_msgs.msg import Point, PoseStamped, Quaternion
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from goal_profiler.recorder import Kind

# rviz / web view colours per waypoint kind (r, g, b)
_KIND_COLOURS = {
    Kind.START: (0.1, 0.8, 0.1), Kind.END: (0.8, 0.1, 0.1), Kind.DWELL: (1.0, 0.6, 0.0),
    Kind.TURN: (0.2, 0.4, 1.0), Kind.DISTANCE: (0.6, 0.6, 0.6), Kind.MANUAL: (0.8, 0.2, 0.8),
}


def yaw_from_quaternion(q):
    """Heading [rad]; None for a zero or non-finite quaternion."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not math.isfinite(norm) or norm < 1e-9:
        return None
    x, y, z, w = q.x / norm, q.y / norm, q.z / norm, q.w / norm
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw):
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def transform_to_pose(transform_stamped):
    """geometry_msgs/TransformStamped → (x, y, yaw) [m, m, rad]."""
    tr = transform_stamped.transform
    return tr.translation.x, tr.translation.y, yaw_from_quaternion(tr.rotation) or 0.0


def pose_to_xyyaw(pose):
    """geometry_msgs/Pose → (x, y, yaw); an unset (zero) quaternion means yaw 0."""
    return pose.position.x, pose.position.y, yaw_from_quaternion(pose.orientation) or 0.0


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
