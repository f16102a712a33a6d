"""Conversions of the simulator node: domain objects to ROS messages and back, no master needed."""
import math
from dataclasses import dataclass

import numpy as np
import pytest

from advanrobot_sim import conversions as conv
from advanrobot_sim.camera import CameraConfig
from advanrobot_sim.laser import LaserConfig
from advanrobot_sim.robot_model import RobotModel
from advanrobot_sim.simulator import PlanarState


@dataclass
class Read:
    stamp_s: float
    epc: str
    reader: str
    port: int
    frame: str
    rssi_dbm: float
    phase_rad: float
    frequency_khz: int


def test_scan_message_describes_the_hokuyo():
    cfg = LaserConfig()
    ranges = np.full(cfg.n_beams, 2.0, np.float32)
    ranges[0] = np.inf
    msg = conv.scan_msg(ranges, 12.5, cfg)
    assert msg.header.stamp.to_sec() == pytest.approx(12.5) and msg.header.frame_id == "laser_link"
    assert len(msg.ranges) == 1081 and msg.ranges[0] == math.inf
    assert msg.angle_min + 1080 * msg.angle_increment == pytest.approx(msg.angle_max)
    assert (msg.range_min, msg.range_max) == (0.02, 10.0)


def test_image_round_trip_and_camera_info():
    img = np.random.default_rng(0).integers(0, 255, (48, 64, 3), dtype=np.uint8)
    msg = conv.image_msg(img, 1.0, "cam")
    assert (msg.encoding, msg.width, msg.height, msg.step) == ("bgr8", 64, 48, 192)
    assert np.array_equal(conv.image_array(msg), img)
    msg.encoding = "mono16"
    with pytest.raises(ValueError, match="mono16"):
        conv.image_array(msg)
    info = conv.camera_info_msg(CameraConfig(), 1.0, "cam")
    assert info.K[0] == pytest.approx(320 / math.tan(math.radians(30))) and info.K[2] == 320


def test_static_transforms_cover_every_frame_of_the_robot():
    robot = RobotModel.from_yaml()
    tfs = conv.static_transforms(robot)
    children = {t.child_frame_id for t in tfs}
    assert {"base_link", "laser_link", "camera_link", "camera_color_optical_frame"} <= children
    assert sum(c.startswith("antenna_") for c in children) == 12
    left = next(t for t in tfs if t.child_frame_id == "antenna_2_1")
    q = left.transform.rotation
    assert (q.z, q.w) == pytest.approx((math.sin(math.pi / 4), math.cos(math.pi / 4)))


def test_odometry_reads_and_fault_request():
    msg = conv.odometry_msg(PlanarState(1.0, 2.0, math.pi / 2, 0.3, -0.1), 5.0, "odom", "base_footprint")
    assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (1.0, 2.0)
    assert msg.pose.pose.orientation.z == pytest.approx(math.sin(math.pi / 4))
    assert (msg.twist.twist.linear.x, msg.twist.twist.angular.z) == (0.3, -0.1)
    arr = conv.reads_msg([Read(3.25, "ABCD", "reader_1", 2, "antenna_1_2", -61.5, 1.25, 866300)], 3.3)
    r = arr.reads[0]
    assert (r.stamp.to_sec(), r.epc, r.reader, r.antenna, r.antenna_frame, r.frequency) == \
           (pytest.approx(3.25), "ABCD", "reader_1", 2, "antenna_1_2", 866300)
    assert r.rssi == pytest.approx(-61.5) and arr.header.stamp.to_sec() == pytest.approx(3.3)

    class Req:
        fault, target, enable, values = " battery_drain ", "", True, [3]

    req = conv.fault_request(Req())
    assert (req.fault, req.values) == ("battery_drain", (3.0,))
