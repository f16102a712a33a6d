"""Message ↔ domain conversions of the navigation stand-ins (the one place that knows both).

Domain side: poses (x [m], y [m], yaw [rad]) as tuples, OccupancyMap, lists of (x, y) points.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Pose, PoseStamped, PoseWithCovarianceStamped, Quaternion, TransformStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry, Path

from advanrobot_sim.map_io import OccupancyMap


def yaw_to_quaternion(yaw):
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def quaternion_to_yaw(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def quaternion_is_valid(q, tol=1e-3):
    """move_base refuses goals whose quaternion is not normalised or is tilted out of the plane."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not math.isfinite(norm) or abs(norm - 1.0) > tol:
        return False
    # the rotated z axis must stay (nearly) vertical
    zz = 1.0 - 2.0 * (q.x * q.x + q.y * q.y) / (norm * norm)
    return zz > 1.0 - tol


def pose_to_tuple(pose):
    return (pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation))


def tuple_to_pose(p):
    pose = Pose()
    pose.position.x, pose.position.y = float(p[0]), float(p[1])
    pose.orientation = yaw_to_quaternion(float(p[2]))
    return pose


def transform_to_tuple(tf_stamped):
    t = tf_stamped.transform
    return (t.translation.x, t.translation.y, quaternion_to_yaw(t.rotation))


def transform_msg(p, parent, child, stamp):
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id, t.child_frame_id = parent, child
    t.transform.translation.x, t.transform.translation.y = float(p[0]), float(p[1])
    t.transform.rotation = yaw_to_quaternion(float(p[2]))
    return t


def odometry_msg(p, v, w, frame, child, stamp):
    msg = Odometry()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, frame, child
    msg.pose.pose = tuple_to_pose(p)
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = float(v), float(w)
    return msg


def pose_with_covariance_msg(p, covariance, frame, stamp):
    msg = PoseWithCovarianceStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    msg.pose.pose = tuple_to_pose(p)
    msg.pose.covariance = [float(c) for c in covariance]
    return msg


def path_msg(points, goal_yaw, frame, stamp):
    """nav_msgs/Path of (x, y) points; headings along the path, the goal's heading at the end."""
    msg = Path()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    for i, (x, y) in enumerate(pts):
        if i + 1 < len(pts):
            yaw = math.atan2(pts[i + 1, 1] - y, pts[i + 1, 0] - x)
        else:
            yaw = goal_yaw
        ps = PoseStamped()
        ps.header = msg.header
        ps.pose = tuple_to_pose((x, y, yaw))
        msg.poses.append(ps)
    return msg


def map_metadata_msg(occ_map, stamp):
    meta = MapMetaData()
    meta.map_load_time = stamp
    meta.resolution = float(occ_map.resolution)
    meta.width, meta.height = occ_map.width, occ_map.height
    meta.origin = tuple_to_pose(occ_map.origin)
    return meta


def occupancy_grid_msg(occ_map, frame, stamp):
    msg = OccupancyGrid()
    msg.header.stamp, msg.header.frame_id = stamp, frame
    msg.info = map_metadata_msg(occ_map, stamp)
    msg.data = np.asarray(occ_map.grid, dtype=np.int8).ravel().tolist()
    return msg


def occupancy_map_from_msg(msg):
    info = msg.info
    grid = np.asarray(msg.data, dtype=np.int8).reshape(info.height, info.width)
    return OccupancyMap(grid=grid, resolution=info.resolution, origin=pose_to_tuple(info.origin),
                        source=f"{msg.header.frame_id} OccupancyGrid")


# the simulator's record of where a map's frame lies in the world (map_io.write_frame_record), on a topic
WORLD_FRAME = "world"
#: where the mapping stand-in's map frame lies in the world (latched, published when the frame is fixed)
MAPPING_FRAME_TOPIC = "/sim/mapping_frame"
#: where the frame of the map map_server's stand-in serves lies in the world, stamped as that /map (frame_id empty
#: when the map has no record: a world plan, or a map made by the real gmapping)
SERVED_MAP_FRAME_TOPIC = "/sim/served_map_frame"


def map_frame_msg(map_in_world, stamp):
    """PoseStamped of a map frame's pose in the world; `map_in_world` None (not known) gives an empty frame_id."""
    msg = PoseStamped()
    msg.header.stamp = stamp
    if map_in_world is None:
        msg.pose.orientation.w = 1.0
        return msg
    msg.header.frame_id = WORLD_FRAME
    msg.pose = tuple_to_pose(map_in_world)
    return msg


def map_frame_from_msg(msg):
    """(x, y, yaw) of the map frame in the world, or None when the sender does not know it."""
    return pose_to_tuple(msg.pose) if msg.header.frame_id == WORLD_FRAME else None

