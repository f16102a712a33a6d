"""The simulator core without ROS: config validation, stepping, sensors due, faults, reproducibility."""
import math
from dataclasses import dataclass

import numpy as np
import pytest

from advanrobot_sim.faults import FaultBook, FaultRequest
from advanrobot_sim.robot_model import RobotModel, RobotModelError
from advanrobot_sim.sim_clock import Pacer, RtfMeter
from advanrobot_sim.simulator import SimConfig, SimConfigError, Simulator
from advanrobot_sim.world import parse_world


def room_world():
    """A 6 m x 4 m room, one movable trolley (disabled), one zone whose marker is 1 m ahead of its start."""
    return parse_world({
        "name": "room", "start_pose": [1.0, 0.0, 0.0],
        "floor": {"outline": [[0, -2], [6, -2], [6, 2], [0, 2]]},
        "zones": [{"name": "z1", "qr_payload": "ADVANROBOT:room:z1", "start": [1.0, 0.0, 0.0], "end": [5, 0, 0]}],
        "obstacles": [{"id": "trolley", "pose": [3.0, 0.0, 0.0], "size": [0.6, 0.4], "movable": True,
                       "enabled": False},
                      {"id": "pillar", "pose": [5.0, 1.5, 0.0], "size": [0.3, 0.3]}],
    })


@dataclass
class FakeRead:
    stamp_s: float
    epc: str
    reader: str
    port: int
    frame: str
    rssi_dbm: float = -60.0
    phase_rad: float = 0.0
    frequency_khz: int = 865700


class FakeRfid:
    """Stands in for rfid_model.RfidSimulator: one read per connected reader per step, records poses."""

    def __init__(self, readers):
        self.connected = dict.fromkeys(readers, True)
        self.poses = []

    def set_reader_connected(self, reader, connected):
        self.connected[reader] = connected

    def step(self, t_s, dt_s, antenna_poses):
        self.poses.append(antenna_poses)
        return [FakeRead(t_s + dt_s / 2, "3034257BF7194E4000001A01", r, 1, f"antenna_{r[-1]}_1")
                for r, ok in self.connected.items() if ok]


def make_sim(**params):
    params.setdefault("odom_noise_linear", 0.0)
    params.setdefault("odom_noise_angular", 0.0)
    params.setdefault("odom_noise_angular_per_m", 0.0)
    robot = RobotModel.from_yaml()
    cfg = SimConfig.from_params(params)
    return Simulator(room_world(), robot, cfg, rfid=FakeRfid(robot.readers))


# --------------------------------------------------------------------- config
def test_config_defaults_and_validation():
    cfg = SimConfig.from_params({})
    assert (cfg.world, cfg.rtf, cfg.step_s, cfg.laser.rate_hz, cfg.seed) == ("library_aisle", 10.0, 0.05, 40.0, 0)
    with pytest.raises(SimConfigError, match=r"~rtf.*>= 0"):
        SimConfig.from_params({"rtf": -1})
    with pytest.raises(SimConfigError, match=r"~step"):
        SimConfig.from_params({"step": 0})
    with pytest.raises(SimConfigError, match=r"~seed.*integer"):
        SimConfig.from_params({"seed": 1.5})
    with pytest.raises(SimConfigError, match=r"~start_pose"):
        SimConfig.from_params({"start_pose": [1, 2]})
    with pytest.raises(SimConfigError, match=r"unknown parameter.*lazer_rate"):
        SimConfig.from_params({"lazer_rate": 10})
    assert SimConfig.from_params({"readers": "reader_1 reader_3"}).readers == ("reader_1", "reader_3")


def test_unknown_reader_and_blocked_start_are_refused():
    robot = RobotModel.from_yaml()
    with pytest.raises(SimConfigError, match=r"unknown reader.*reader_9"):
        Simulator(room_world(), robot, SimConfig.from_params({"readers": ["reader_9"]}))
    with pytest.raises(SimConfigError, match=r"overlaps an obstacle"):
        Simulator(room_world(), robot, SimConfig.from_params({"start_pose": [0.1, 0.0, 0.0]}))


# --------------------------------------------------------------------- robot model
def test_robot_model_frames_and_antennas():
    robot = RobotModel.from_yaml()
    assert len(robot.antennas) == 12 and robot.readers == ["reader_1", "reader_2", "reader_3"]
    left = robot.in_base("antenna_1_2")
    right = robot.in_base("antenna_3_4")
    assert left[:3, 3] == pytest.approx([0.0, robot.antenna_offset, 0.72])     # height above the floor
    assert left[:3, 0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)             # boresight to the left
    assert right[:3, 0] == pytest.approx([0.0, -1.0, 0.0], abs=1e-12)
    poses = robot.antenna_poses(2.0, 1.0, math.pi / 2)
    assert poses["antenna_1_2"][:3, 3] == pytest.approx([2.0 - robot.antenna_offset, 1.0, 0.72])
    assert poses["antenna_1_2"][:3, 0] == pytest.approx([-1.0, 0.0, 0.0], abs=1e-12)
    optical = robot.in_base("camera_color_optical_frame")
    assert optical[:3, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-6)            # optical z looks forward


def test_robot_model_errors_name_the_key():
    with pytest.raises(RobotModelError, match=r"base.radius"):
        RobotModel.from_dict({"base": {"radius": -1}, "readers": {}}, "r.yaml")
    with pytest.raises(RobotModelError, match=r"readers.r1\[0\].side"):
        RobotModel.from_dict({"base": {k: 1.0 for k in ("radius", "max_linear_speed", "max_angular_speed",
                                                        "max_linear_accel", "max_angular_accel")},
                              "readers": {"r1": [{"port": 1, "frame": "a", "side": "up", "height": 1}]},
                              "antenna_offset": 0.2}, "r.yaml")


# --------------------------------------------------------------------- stepping
def test_step_produces_scans_at_the_laser_rate_and_reads_per_reader():
    sim = make_sim(laser_rate=40.0, camera_rate=2.0)
    scans = images = 0
    for _ in range(40):                       # 2 s
        out = sim.step()
        scans += len(out.scans)
        images += len(out.images)
        assert set(out.reads) == {"reader_1", "reader_2", "reader_3"}
        assert all(len(r) == 1 for r in out.reads.values())
    assert out.t_s == pytest.approx(2.0)
    assert scans == 81                        # t = 0, 0.025, ..., 2.0
    assert images == 5                        # t = 0, 0.5, ..., 2.0
    assert out.battery.percentage < 1.0


def test_driving_moves_truth_and_exact_odometry_and_antennas_follow():
    sim = make_sim()
    for _ in range(60):
        sim.set_command(0.5, 0.0)
        out = sim.step(want_images=False)
    assert out.truth.x > 1.0 + 1.0                  # accelerated then cruised east
    assert out.odom.x == pytest.approx(out.truth.x - 1.0, abs=1e-9)
    assert out.odom.y == pytest.approx(0.0, abs=1e-9)
    poses = sim.rfid.poses[-1]
    assert poses["antenna_1_1"][0, 3] == pytest.approx(out.truth.x - 0.5 * 0.05 / 2, abs=0.02)


def test_collision_with_an_injected_box_stops_the_base_and_is_reported():
    sim = make_sim()
    res = sim.inject_fault(FaultRequest("block_aisle", "trolley", True))
    assert res.success and res.obstacles_changed
    collided = False
    for _ in range(200):
        sim.set_command(0.5, 0.0)
        collided |= sim.step(want_images=False).collided
    assert collided
    assert sim.base.x < 3.0 - 0.3 - 0.25 + 1e-6     # stopped before the trolley's face at x = 2.7
    base = {n: (lvl, msg) for n, lvl, msg, _ in sim.health()}["base"]
    assert base[0] == 1 and "collision" in base[1]
    # Removing the trolley frees the way.
    assert sim.inject_fault(FaultRequest("block_aisle", "trolley", False)).success
    for _ in range(40):
        sim.set_command(0.5, 0.0)
        sim.step(want_images=False)
    assert sim.base.x > 3.0


def test_scan_sees_an_added_box():
    sim = make_sim(laser_noise=0.0)
    ahead = sim.config.laser.n_beams // 2
    before = sim.step(want_images=False).scans[0][1][ahead]
    sim.inject_fault(FaultRequest("block_aisle", "box_1", True, (2.5, 0.0, 0.0, 0.4, 0.4)))
    after = sim.step(want_images=False).scans[0][1][ahead]
    laser_x = 1.0 + sim.laser_offset[0]
    assert before == pytest.approx(6.0 - laser_x, abs=1e-4)
    assert after == pytest.approx(2.3 - laser_x, abs=1e-4)


def test_camera_at_zone_start_sees_the_payload_and_camera_fail_stops_images():
    sim = make_sim()
    out = sim.step()
    assert out.images and out.images[0][2] == "ADVANROBOT:room:z1"
    sim.inject_fault(FaultRequest("camera_fail", "", True))
    assert all(not sim.step().images for _ in range(30))
    assert {n: lvl for n, lvl, _m, _v in sim.health()}["camera"] == 2
    sim.inject_fault(FaultRequest("camera_fail", "", False))
    assert any(sim.step().images for _ in range(30))


def test_reader_disconnect_stops_its_reads_and_it_comes_back():
    sim = make_sim()
    assert sim.inject_fault(FaultRequest("reader_disconnect", "reader_2", True)).success
    out = sim.step()
    assert "reader_2" not in out.reads and sim.rfid.connected["reader_2"] is False
    assert set(out.reads) == {"reader_1", "reader_3"}
    sim.inject_fault(FaultRequest("reader_disconnect", "reader_2", False))
    assert "reader_2" in sim.step().reads


def test_battery_drain_fault():
    normal, fast = make_sim(), make_sim()
    assert fast.inject_fault(FaultRequest("battery_drain", "", True, (50.0,))).success
    for _ in range(100):
        a, b = normal.step(False).battery, fast.step(False).battery
    assert (1 - b.percentage) == pytest.approx(50 * (1 - a.percentage), rel=0.01)


def test_faults_at_start_from_the_parameter():
    sim = make_sim(faults=[{"fault": "reader_disconnect", "target": "reader_1"}])
    assert sim.fault_log[0][1].success and "reader_1" not in sim.step().reads


def test_same_seed_same_run_other_seed_other_noise():
    def run(seed):
        sim = make_sim(seed=seed, odom_noise_linear=0.02, odom_noise_angular=0.02)
        for _ in range(50):
            sim.set_command(0.4, 0.3)
            out = sim.step(want_images=False)
        return out.odom.x, out.odom.yaw, out.scans[0][1][:50].tolist()

    assert run(7) == run(7)
    assert run(7) != run(8)


# --------------------------------------------------------------------- fault book
def test_fault_book_refuses_bad_requests_with_the_reason():
    book = FaultBook.for_world(room_world(), ["reader_1", "reader_2"])
    cases = [
        (FaultRequest("earthquake"), "unknown fault 'earthquake'"),
        (FaultRequest("reader_disconnect", "reader_7"), "unknown reader 'reader_7'"),
        (FaultRequest("block_aisle", "pillar", True), "not movable"),
        (FaultRequest("block_aisle", "ghost", True), "unknown obstacle 'ghost'"),
        (FaultRequest("block_aisle", "new", True, (1.0, 2.0, 0.0)), "got 3 values"),
        (FaultRequest("move_obstacle", "new", True, (1.0, 2.0, 0.0)), "does not exist"),
        (FaultRequest("battery_drain", "", True, (-2.0,)), "factor > 0"),
        (FaultRequest("localization_jump", "", True, (1.0,)), "[dx, dy, dyaw]"),
        (FaultRequest("battery_drain", "", True, (float("nan"),)), "finite"),
    ]
    for req, text in cases:
        res = book.apply(req)
        assert not res.success and text in res.message, (req, res.message)
    assert len(book.history) == len(cases)
    assert book.active() == []


def test_fault_book_keeps_state():
    book = FaultBook.for_world(room_world(), ["reader_1"])
    book.apply(FaultRequest("reader_disconnect", "reader_1", True))
    book.apply(FaultRequest("localization_jump", "", True, (0.5, -0.2, 0.1)))
    book.apply(FaultRequest("move_obstacle", "trolley", True, (4.0, 1.0, 0.5)))
    assert book.obstacles["trolley"].pose.x == 4.0 and book.obstacles["trolley"].enabled
    assert book.localization_offset.x == 0.5
    assert "reader_disconnect reader_1" in book.active()
    book.apply(FaultRequest("localization_jump", "", False))
    book.apply(FaultRequest("reader_disconnect", "reader_1", False))
    assert book.active() == []


# --------------------------------------------------------------------- clock
class FakeWall:
    def __init__(self):
        self.t = 100.0
        self.slept = []

    def __call__(self):
        return self.t

    def sleep(self, s):
        self.slept.append(s)
        self.t += s


def test_pacer_keeps_the_real_time_factor_and_meter_measures_it():
    wall = FakeWall()
    pacer, meter = Pacer(10.0, wall_clock=wall, sleep=wall.sleep), RtfMeter(wall_clock=wall)
    for i in range(1, 201):
        wall.t += 0.001                          # the step itself costs 1 ms of wall time
        pacer.wait(i * 0.05)
        meter.add(i * 0.05)
    assert meter.rtf() == pytest.approx(10.0, rel=0.01)
    assert Pacer(0.0, wall_clock=wall, sleep=wall.sleep).wait(5.0) == 0.0


def test_pacer_does_not_burst_after_falling_behind():
    wall = FakeWall()
    pacer = Pacer(10.0, wall_clock=wall, sleep=wall.sleep)
    pacer.wait(0.0)
    wall.t += 5.0                                # a long stall
    pacer.wait(0.05)
    slept = len(wall.slept)
    pacer.wait(0.10)
    assert len(wall.slept) == slept + 1 and wall.slept[-1] == pytest.approx(0.005)
    with pytest.raises(ValueError):
        Pacer(-1.0)


def test_scan_ranges_are_float32_and_sized():
    sim = make_sim()
    ranges = sim.step().scans[0][1]
    assert ranges.dtype == np.float32 and ranges.shape == (1081,)
