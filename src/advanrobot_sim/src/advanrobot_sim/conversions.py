"""Conversions between the simulator's domain objects and ROS messages (the one place that knows both).

Times in the domain are float seconds of sim time; here they become rospy.Time. Poses are planar
(x, y [m], yaw [rad]) or 4x4 matrices; here they become geometry_msgs. Used by sim_node.py only.
"""
from __future__ import annotations

import math

import numpy as np
import rospy
from geometry_msgs.msg import Pose2D, Quaternion, TransformStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import BatteryState, CameraInfo, Image, LaserScan

from advanrobot_msgs.msg import TagRead, TagReadArray
from advanrobot_sim.faults import FaultRequest


def stamp(t_s):
    return rospy.Time.from_sec(max(0.0, t_s))


def yaw_quaternion(yaw):
    return Quaternion(0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def clock_msg(t_s):
    return Clock(clock=stamp(t_s))


def command_from_twist(msg):
    """geometry_msgs/Twist -> (linear x [m/s], angular z [rad/s]); the other axes do not apply to the base."""
    return float(msg.linear.x), float(msg.angular.z)


def fault_request(req):
    """advanrobot_msgs/InjectFault request -> FaultRequest."""
    return FaultRequest(fault=req.fault.strip(), target=req.target.strip(), enable=bool(req.enable),
                        values=tuple(float(v) for v in req.values))


def odometry_msg(state, t_s, frame_id, child_frame_id, pose_var=(1e-4, 1e-4, 1e-4), twist_var=(1e-4, 1e-4)):
    """A PlanarState as nav_msgs/Odometry; pose_var: x, y, yaw variances, twist_var: linear, angular."""
    msg = Odometry()
    msg.header.stamp = stamp(t_s)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position.x = state.x
    msg.pose.pose.position.y = state.y
    msg.pose.pose.orientation = yaw_quaternion(state.yaw)
    cov = [0.0] * 36
    cov[0], cov[7], cov[35] = pose_var
    cov[14] = cov[21] = cov[28] = 1e6  # z, roll, pitch are not estimated by a planar base
    msg.pose.covariance = cov
    msg.twist.twist.linear.x = state.linear
    msg.twist.twist.angular.z = state.angular
    tcov = [0.0] * 36
    tcov[0], tcov[35] = twist_var
    tcov[7] = tcov[14] = tcov[21] = tcov[28] = 1e6
    msg.twist.covariance = tcov
    return msg


def planar_transform(parent, child, x, y, yaw, t_s):
    tf = TransformStamped()
    tf.header.stamp = stamp(t_s)
    tf.header.frame_id = parent
    tf.child_frame_id = child
    tf.transform.translation.x = x
    tf.transform.translation.y = y
    tf.transform.rotation = yaw_quaternion(yaw)
    return tf


def static_transforms(robot, t_s=0.0):
    """The robot's static frames (robot.yaml, antennas included) as TransformStamped for /tf_static."""
    out = []
    for f in robot.frames:
        tf = TransformStamped()
        tf.header.stamp = stamp(t_s)
        tf.header.frame_id = f.parent
        tf.child_frame_id = f.frame
        tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = f.xyz
        qx, qy, qz, qw = Rotation.from_euler("xyz", f.rpy).as_quat()
        tf.transform.rotation = Quaternion(qx, qy, qz, qw)
        out.append(tf)
    return out


def scan_msg(ranges, t_s, config, frame_id="laser_link"):
    msg = LaserScan()
    msg.header.stamp = stamp(t_s)
    msg.header.frame_id = frame_id
    msg.angle_min = config.angle_min_rad
    msg.angle_max = config.angle_min_rad + (config.n_beams - 1) * config.angle_increment_rad
    msg.angle_increment = config.angle_increment_rad
    msg.scan_time = config.scan_time_s
    msg.time_increment = config.scan_time_s * (270.0 / 360.0) / config.n_beams
    msg.range_min = config.range_min_m
    msg.range_max = config.range_max_m
    msg.ranges = np.asarray(ranges, dtype=np.float32).tolist()
    return msg


def image_msg(img, t_s, frame_id):
    """A bgr8 (h, w, 3) uint8 array as sensor_msgs/Image."""
    msg = Image()
    msg.header.stamp = stamp(t_s)
    msg.header.frame_id = frame_id
    msg.height, msg.width = int(img.shape[0]), int(img.shape[1])
    msg.encoding = "bgr8"
    msg.is_bigendian = 0
    msg.step = msg.width * 3
    msg.data = np.ascontiguousarray(img, dtype=np.uint8).tobytes()
    return msg


def image_array(msg):
    """sensor_msgs/Image (bgr8 or rgb8) -> (h, w, 3) bgr uint8 array; for tests and consumers of the stream."""
    if msg.encoding not in ("bgr8", "rgb8"):
        raise ValueError(f"image encoding '{msg.encoding}' is not supported (bgr8 or rgb8 expected)")
    img = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.step)[:, :msg.width * 3]
    img = img.reshape(msg.height, msg.width, 3)
    return img[..., ::-1].copy() if msg.encoding == "rgb8" else img


def camera_info_msg(config, t_s, frame_id):
    msg = CameraInfo()
    msg.header.stamp = stamp(t_s)
    msg.header.frame_id = frame_id
    msg.width, msg.height = config.width_px, config.height_px
    msg.distortion_model = "plumb_bob"
    msg.D = [0.0] * 5
    k = config.intrinsics()
    msg.K = k.flatten().tolist()
    msg.R = np.eye(3).flatten().tolist()
    msg.P = np.hstack([k, np.zeros((3, 1))]).flatten().tolist()
    return msg


def battery_msg(reading, t_s):
    msg = BatteryState()
    msg.header.stamp = stamp(t_s)
    msg.voltage = reading.voltage_v
    msg.current = reading.current_a
    msg.charge = reading.charge_ah
    msg.capacity = reading.capacity_ah
    msg.design_capacity = reading.capacity_ah
    msg.percentage = reading.percentage
    msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    msg.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_GOOD
    msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LIFE
    msg.present = True
    msg.location = "base"
    return msg


def reads_msg(reads, t_s):
    """SimReads (rfid_model) of one reader -> advanrobot_msgs/TagReadArray, each read with its own stamp."""
    msg = TagReadArray()
    msg.header.stamp = stamp(t_s)
    msg.reads = [TagRead(stamp=stamp(r.stamp_s), epc=r.epc, reader=r.reader, antenna=int(r.port),
                         antenna_frame=r.frame, rssi=float(r.rssi_dbm), phase=float(r.phase_rad),
                         frequency=int(r.frequency_khz)) for r in reads]
    return msg


def pose2d_msg(x, y, yaw):
    return Pose2D(x=x, y=y, theta=yaw)
