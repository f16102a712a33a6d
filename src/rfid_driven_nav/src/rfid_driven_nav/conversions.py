"""Message <-> domain conversions of rfid_driven_nav, in one place (imports message classes, not rospy)."""

from geometry_msgs.msg import Twist

from advanrobot_common import geometry
from advanrobot_msgs.msg import NavControlState
from rfid_driven_nav.reads import Read


def stamp_s(stamp):
    """A genpy Time/Duration as float seconds (faster than to_sec() on the hot path)."""
    return stamp.secs + 1e-9 * stamp.nsecs


def reads_from_msg(msg):
    """advanrobot_msgs/TagReadArray -> list of Read (stamps in seconds; 0 means unstamped)."""
    return [Read(r.epc, r.stamp.secs + 1e-9 * r.stamp.nsecs, r.reader, r.antenna, r.antenna_frame, r.rssi)
            for r in msg.reads]


def state_to_msg(status, stamp):
    """ControlStatus -> advanrobot_msgs/NavControlState stamped `stamp` (a rospy.Time)."""
    msg = NavControlState()
    msg.header.stamp = stamp
    msg.state = int(status.state)
    msg.new_read_rate = status.rate_items_s
    msg.window = status.window_s
    msg.th_twist = status.th_twist
    msg.th_journey = status.th_journey
    msg.inventory_size = status.inventory_size
    msg.window_new_reads = status.window_new_reads
    msg.total_reads = status.total_reads
    msg.time_in_state = status.time_in_state_s
    msg.reason = status.reason
    return msg


def twist_msg(angular_z_rad_s=0.0):
    """An in-place rotation command (linear velocity zero) [rad/s]; the default is the stop command."""
    msg = Twist()
    msg.angular.z = angular_z_rad_s
    return msg


def pose_from_transform(transform):
    """geometry_msgs/TransformStamped (map -> base) -> (x [m], y [m], yaw [rad])."""
    return geometry.planar_pose_from_transform(transform.transform)
