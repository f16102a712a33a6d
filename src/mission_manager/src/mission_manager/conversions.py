"""Message <-> domain conversions of the mission manager (the only module that knows both)."""

import numpy as np

from advanrobot_common import geometry
from advanrobot_common.odometry import Odometer  # noqa: F401 (the node's distance counter)
from mission_manager.site import Pose2D

_CHANNELS = {"mono8": 1, "8UC1": 1, "bgr8": 3, "rgb8": 3, "8UC3": 3, "bgra8": 4, "rgba8": 4, "8UC4": 4}


class ImageError(ValueError):
    """An image message this node cannot read."""


def image_to_array(msg):
    """sensor_msgs/Image -> uint8 numpy array (grey HxW or BGR HxWx3), without cv_bridge."""
    if msg is None or msg.width == 0 or msg.height == 0:
        return None
    channels = _CHANNELS.get(msg.encoding)
    if channels is None:
        raise ImageError(f"image encoding {msg.encoding!r} not supported; use one of {sorted(_CHANNELS)}")
    data = np.frombuffer(msg.data, dtype=np.uint8)
    if msg.step < msg.width * channels or data.size < msg.step * msg.height:
        raise ImageError(f"image data too short: {data.size} bytes for {msg.height} rows of step {msg.step}")
    rows = data[: msg.step * msg.height].reshape(msg.height, msg.step)[:, : msg.width * channels]
    if channels == 1:
        return rows.reshape(msg.height, msg.width).copy()
    image = rows.reshape(msg.height, msg.width, channels)
    if msg.encoding.startswith("rgb"):
        image = image[:, :, 2::-1]
    elif channels == 4:
        image = image[:, :, :3]
    return np.ascontiguousarray(image)


def array_to_image(array, stamp=None, frame_id="camera_link"):
    """uint8 numpy array (grey or BGR) -> sensor_msgs/Image (used by tests and the fakes)."""
    from sensor_msgs.msg import Image

    msg = Image()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.height, msg.width = array.shape[:2]
    msg.encoding = "mono8" if array.ndim == 2 else "bgr8"
    msg.step = msg.width * (1 if array.ndim == 2 else 3)
    msg.data = np.ascontiguousarray(array, dtype=np.uint8).tobytes()
    return msg


def yaw_to_quaternion(yaw):
    """geometry_msgs/Quaternion of the heading `yaw` [rad]."""
    from geometry_msgs.msg import Quaternion

    return Quaternion(*geometry.quaternion_from_yaw(yaw))


def quaternion_to_yaw(q):
    """Heading [rad] of a quaternion; a zero or non-finite one (unset orientation) means 0."""
    return geometry.yaw_from_quaternion(q, default=0.0)


def pose2d_to_pose(pose):
    from geometry_msgs.msg import Point, Pose

    return Pose(position=Point(x=pose.x, y=pose.y, z=0.0), orientation=yaw_to_quaternion(pose.yaw))


def pose_to_pose2d(pose):
    return Pose2D(pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation))


def transform_to_pose2d(transform):
    """geometry_msgs/Transform (a tf lookup) -> Pose2D."""
    return Pose2D(transform.translation.x, transform.translation.y, quaternion_to_yaw(transform.rotation))


def pose2d_to_pose_stamped(pose, stamp, frame_id="map"):
    from geometry_msgs.msg import PoseStamped

    msg = PoseStamped(pose=pose2d_to_pose(pose))
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    return msg


def initial_pose(pose, stamp, std_xy_m, std_yaw_rad, frame_id="map"):
    """PoseWithCovarianceStamped for /initialpose: x, y, yaw variances on the 6x6 diagonal (row-major)."""
    from geometry_msgs.msg import PoseWithCovarianceStamped

    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.pose.pose = pose2d_to_pose(pose)
    cov = [0.0] * 36
    cov[0] = cov[7] = std_xy_m ** 2
    cov[35] = std_yaw_rad ** 2
    msg.pose.covariance = cov
    return msg


def zone_to_msg(zone):
    import rospy

    from advanrobot_msgs.msg import Zone

    unknown = Pose2D(0.0, 0.0, 0.0)   # a zone not recognised yet has no poses (mapped false)
    msg = Zone(name=zone.name, qr_payload=zone.qr_payload, start_pose=pose2d_to_pose(zone.start or unknown),
               end_pose=pose2d_to_pose(zone.end or unknown), mapped=zone.mapped)
    if zone.mapped:
        msg.map_file, msg.waypoints_file = zone.map_file, zone.waypoints_file
        msg.mapped_at = rospy.Time.from_sec(zone.mapped_at.timestamp())
    return msg


def summary_to_msg(summary):
    from advanrobot_msgs.msg import ZoneSummary

    return ZoneSummary(zone=summary.zone, selected=summary.selected, status=summary.status, items=summary.items,
                       waypoints_total=summary.waypoints_total, waypoints_reached=summary.waypoints_reached,
                       waypoints_passed=summary.waypoints_passed, waypoints_skipped=summary.waypoints_skipped,
                       duration=summary.duration, distance=summary.distance, message=summary.message,
                       filter=summary.filter, items_raw=summary.items_raw, items_own=summary.items_own,
                       items_other=summary.items_other, expected=summary.expected, found=summary.found,
                       accuracy=summary.accuracy, epcs=list(summary.epcs), filter_spec=summary.filter_spec)

