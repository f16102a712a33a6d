"""The simulator core: owns the world state and steps base, odometry, sensors, battery and readers.

One fixed step in sim time moves the base, integrates the odometry, casts the laser scans and
renders the camera frames that fall due within the step, draws the battery and asks the RFID model
for the reads of the step. Everything is deterministic given the seed (issue 3, item 6): each part
draws from its own random stream spawned from it. The ROS node (sim_node.py) only paces this loop,
converts and publishes; the benchmark runs the same core without ROS. No rospy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from advanrobot_sim.base import CollisionChecker, DiffDriveBase, Odometry, OdometryNoise, normalize_angle
from advanrobot_sim.battery import Battery, BatteryConfig
from advanrobot_sim.camera import Camera, CameraConfig, zone_markers
from advanrobot_sim.faults import FaultBook, FaultRequest
from advanrobot_sim.laser import LaserConfig, LaserScanner
from advanrobot_sim.robot_model import DEFAULT_ROBOT_YAML

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels


class SimConfigError(ValueError):
    """A bad simulator parameter: the message names the parameter, what was expected and what came."""


@dataclass(frozen=True)
class SimConfig:
    """The validated parameters of a run (every one is documented in the package README)."""

    world: str = "library_aisle"
    rtf: float = 10.0
    seed: int = 0
    robot: str = DEFAULT_ROBOT_YAML
    readers: Tuple[str, ...] = ()          # readers of robot.yaml to simulate; empty: all
    rfid: dict = field(default_factory=dict)
    step_s: float = 0.05
    cmd_vel_timeout_s: float = 0.5
    start_pose: Optional[Tuple[float, float, float]] = None
    laser: LaserConfig = field(default_factory=LaserConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    battery: BatteryConfig = field(default_factory=BatteryConfig)
    odom_noise: OdometryNoise = field(default_factory=lambda: OdometryNoise(0.005, 0.01, 0.002))
    diagnostic_period_s: float = 1.0
    faults: Tuple[FaultRequest, ...] = ()

    @classmethod
    def from_params(cls, params):
        """Build from a flat parameter mapping (the node's private parameters); unknown keys are refused."""
        p = dict(params)
        known = {"world", "rtf", "seed", "robot", "readers", "rfid", "step", "cmd_vel_timeout", "start_pose",
                 "laser_rate", "laser_noise", "laser_range_max", "camera_rate", "camera_width", "camera_height",
                 "camera_noise", "camera_range_max", "marker_size", "battery_capacity", "battery_initial",
                 "battery_idle_power", "odom_noise_linear", "odom_noise_angular", "odom_noise_angular_per_m",
                 "diagnostic_period", "faults"}
        unknown = sorted(set(p) - known)
        if unknown:
            raise SimConfigError(f"unknown parameter(s) {unknown}; known: {sorted(known)}")

        def num(name, default, lo=None, hi=None, lo_open=False, kind=float):
            v = p.get(name, default)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or (kind is int and not isinstance(v, int)) \
                    or not math.isfinite(v):
                raise SimConfigError(f"parameter ~{name}: expected {'an integer' if kind is int else 'a number'},"
                                     f" got {v!r}")
            if lo is not None and (v < lo or (lo_open and v == lo)):
                raise SimConfigError(f"parameter ~{name}: expected {'>' if lo_open else '>='} {lo}, got {v!r}")
            if hi is not None and v > hi:
                raise SimConfigError(f"parameter ~{name}: expected <= {hi}, got {v!r}")
            return kind(v)

        def text(name, default):
            v = p.get(name, default)
            if not isinstance(v, str) or not v:
                raise SimConfigError(f"parameter ~{name}: expected a non-empty string, got {v!r}")
            return v

        start = p.get("start_pose")
        if start in (None, "", []):
            start = None
        elif (not isinstance(start, (list, tuple)) or len(start) != 3
              or not all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in start)):
            raise SimConfigError(f"parameter ~start_pose: expected [x, y, yaw] in metres and radians, got {start!r}")
        else:
            start = tuple(float(a) for a in start)
        readers = p.get("readers", [])
        if isinstance(readers, str):
            readers = [r for r in readers.replace(",", " ").split() if r]
        if not isinstance(readers, (list, tuple)) or not all(isinstance(r, str) and r for r in readers):
            raise SimConfigError(f"parameter ~readers: expected a list of reader names, got {readers!r}")
        rfid = p.get("rfid", {}) or {}
        if not isinstance(rfid, dict):
            raise SimConfigError(f"parameter ~rfid: expected a mapping of RFID model parameters, got {rfid!r}")
        faults = []
        for i, f in enumerate(p.get("faults", []) or []):
            if not isinstance(f, dict) or not isinstance(f.get("fault"), str):
                raise SimConfigError(f"parameter ~faults[{i}]: expected {{fault, target, enable, values}}, got {f!r}")
            faults.append(FaultRequest(f["fault"], str(f.get("target", "")), bool(f.get("enable", True)),
                                       tuple(f.get("values", []))))
        step = num("step", 0.05, 0.0, 0.2, lo_open=True)
        laser = LaserConfig(rate_hz=num("laser_rate", 40.0, 0.0, lo_open=True),
                            noise_std_m=num("laser_noise", 0.01, 0.0),
                            range_max_m=num("laser_range_max", 10.0, 0.1))
        camera = CameraConfig(rate_hz=num("camera_rate", 2.0, 0.0),
                              width_px=num("camera_width", 640, 64, 4096, kind=int),
                              height_px=num("camera_height", 480, 48, 4096, kind=int),
                              noise_std=num("camera_noise", 4.0, 0.0, 60.0),
                              range_max_m=num("camera_range_max", 2.5, 0.6),
                              marker_size_m=num("marker_size", 0.45, 0.05, 2.0))
        battery = BatteryConfig(capacity_ah=num("battery_capacity", 35.0, 0.0, lo_open=True),
                                initial_percentage=num("battery_initial", 1.0, 0.0, 1.0),
                                idle_power_w=num("battery_idle_power", 70.0, 0.0))
        noise = OdometryNoise(num("odom_noise_linear", 0.005, 0.0, 1.0), num("odom_noise_angular", 0.01, 0.0, 1.0),
                              num("odom_noise_angular_per_m", 0.002, 0.0, 1.0))
        return cls(world=text("world", "library_aisle"), rtf=num("rtf", 10.0, 0.0), seed=num("seed", 0, 0, kind=int),
                   robot=text("robot", DEFAULT_ROBOT_YAML), readers=tuple(readers), rfid=dict(rfid), step_s=step,
                   cmd_vel_timeout_s=num("cmd_vel_timeout", 0.5, 0.0, lo_open=True), start_pose=start, laser=laser,
                   camera=camera, battery=battery, odom_noise=noise,
                   diagnostic_period_s=num("diagnostic_period", 1.0, 0.0, lo_open=True), faults=tuple(faults))


@dataclass(frozen=True)
class PlanarState:
    """A planar pose [m, m, rad] with its velocities [m/s, rad/s]."""

    x: float
    y: float
    yaw: float
    linear: float = 0.0
    angular: float = 0.0


@dataclass
class StepOutput:
    """Everything one step produced, stamped in sim time [s]."""

    t_s: float                               # sim time at the end of the step (the /clock value)
    truth: PlanarState                       # base_footprint in the world (map) frame
    odom: PlanarState                        # base_footprint in the odom frame
    collided: bool
    scans: List[Tuple[float, np.ndarray]]    # (stamp, ranges) of the scans due in the step
    images: List[Tuple[float, np.ndarray, Optional[str]]]  # (stamp, bgr8 image, payload in view)
    reads: Dict[str, list]                   # reader -> SimReads of the step, connected readers only
    battery: object                          # BatteryReading


def build_rfid(world, robot, readers, rfid_params, seed):
    """The RFID model of H1's rfid_model module for the given readers of the robot."""
    from advanrobot_sim.rfid_model import AntennaPort, RfidConfig, RfidSimulator

    ports = [AntennaPort(a.reader, a.port, a.frame) for a in robot.antennas if a.reader in readers]
    return RfidSimulator(world, ports, RfidConfig.from_dict(dict(rfid_params)), seed)


class Simulator:
    """World, robot and sensors stepped together; `rfid` is an RfidSimulator-like object or None."""

    def __init__(self, world, robot, config, rfid=None):
        self.world = world
        self.robot = robot
        self.config = config
        known = robot.readers
        unknown = [r for r in config.readers if r not in known]
        if unknown:
            raise SimConfigError(f"parameter ~readers: unknown reader(s) {unknown}; {robot.source} has {known}")
        self.readers = list(config.readers) or known
        streams = np.random.SeedSequence(config.seed).spawn(4)
        rng = [np.random.default_rng(s) for s in streams]
        start = config.start_pose or world.start_pose.as_list()
        self.start = tuple(float(a) for a in start)
        self.base = DiffDriveBase(robot.limits, *self.start, cmd_timeout_s=config.cmd_vel_timeout_s)
        self.odom = Odometry(config.odom_noise, rng[0])
        segments = world.segments()
        self.checker = CollisionChecker(segments, robot.limits.radius)
        self.laser_offset = robot.planar_offset("laser_link")
        self.camera_offset = robot.planar_offset("camera_link")
        self.laser = LaserScanner(config.laser, segments, rng[1])
        self.camera = Camera(config.camera, zone_markers(world.zones), rng[2], occluders=segments)
        self.battery = Battery(config.battery)
        self.faults = FaultBook.for_world(world, self.readers)
        self.rfid = rfid
        self.t_s = 0.0
        self._steps = 0
        self._next_scan_s = 0.0
        self._next_image_s = 0.0
        self.last_collision = None           # (t_s, x, y) of the latest collision stop
        self.last_payload = None
        self.reads_total = dict.fromkeys(self.readers, 0)
        self.images_total = 0
        self.scans_total = 0
        if self.base_clearance() < 0:
            raise SimConfigError(f"start pose {list(self.start)} of world '{world.name}' overlaps an obstacle "
                                 f"(clearance {self.base_clearance():.2f} m); set ~start_pose to a free pose")
        self.fault_log = [(r, self.inject_fault(r)) for r in config.faults]

    # ------------------------------------------------------------------ inputs
    def set_command(self, linear, angular):
        """A /cmd_vel [m/s, rad/s], received now (at the current sim time)."""
        return self.base.set_command(linear, angular, self.t_s)

    def inject_fault(self, req):
        """Apply a FaultRequest; returns its FaultResult (success False with the reason on bad input)."""
        result = self.faults.apply(req, self.t_s)
        if result.obstacles_changed:
            self.world.obstacles = list(self.faults.obstacles.values())
            segments = self.world.segments()
            self.checker.set_segments(segments)
            self.laser.set_segments(segments)
            self.camera.occluders = segments
        if result.readers_changed and self.rfid is not None:
            self.rfid.set_reader_connected(req.target, not req.enable)
        self.battery.drain_factor = self.faults.battery_drain_factor
        return result

    def base_clearance(self):
        return self.checker.clearance(self.base.x, self.base.y)

    # ------------------------------------------------------------------ stepping
    def _sensor_pose(self, x, y, yaw, offset):
        ox, oy, oyaw, _z = offset
        c, s = math.cos(yaw), math.sin(yaw)
        return x + c * ox - s * oy, y + s * ox + c * oy, normalize_angle(yaw + oyaw)

    def step(self, want_images=True):
        """Advance one fixed step; `want_images` False skips rendering (nobody subscribed)."""
        dt = self.config.step_s
        t0 = self.t_s
        x0, y0, yaw0 = self.base.x, self.base.y, self.base.yaw
        moved = self.base.step(t0, dt, self.checker)
        self.odom.step(moved.linear, moved.angular, dt)
        self._steps += 1
        t1 = self._steps * dt        # no accumulated rounding: step n ends at n * dt
        self.t_s = t1
        if moved.collided:
            self.last_collision = (t1, moved.x, moved.y)

        def pose_at(t):
            f = (t - t0) / dt
            dyaw = normalize_angle(moved.yaw - yaw0)
            return x0 + f * (moved.x - x0), y0 + f * (moved.y - y0), normalize_angle(yaw0 + f * dyaw)

        scans = []
        period = 1.0 / self.config.laser.rate_hz
        while self._next_scan_s <= t1 + 1e-9:
            stamp = max(self._next_scan_s, t0)
            lx, ly, lyaw = self._sensor_pose(*pose_at(stamp), self.laser_offset)
            scans.append((stamp, self.laser.scan(lx, ly, lyaw)))
            self._next_scan_s += period
        self.scans_total += len(scans)

        images = []
        if self.config.camera.rate_hz > 0:
            cperiod = 1.0 / self.config.camera.rate_hz
            while self._next_image_s <= t1 + 1e-9:
                stamp = max(self._next_image_s, t0)
                self._next_image_s += cperiod
                if want_images and not self.faults.camera_failed:
                    cx, cy, cyaw = self._sensor_pose(*pose_at(stamp), self.camera_offset)
                    img, payload = self.camera.render(cx, cy, cyaw)
                    self.last_payload = payload
                    images.append((stamp, img, payload))
            self.images_total += len(images)

        reads = {}
        if self.rfid is not None:
            # Antenna poses at mid-step: reads are stamped within [t0, t1) and the pose error stays < v*dt/2.
            poses = self.robot.antenna_poses(*pose_at(t0 + dt / 2))
            connected = [r for r in self.readers if r not in self.faults.disconnected_readers]
            reads = {r: [] for r in connected}
            for read in self.rfid.step(t0, dt, poses):
                if read.reader in reads:
                    reads[read.reader].append(read)
            for r, rs in reads.items():
                self.reads_total[r] += len(rs)

        battery = self.battery.step(moved.linear, moved.angular, dt)
        truth = PlanarState(moved.x, moved.y, moved.yaw, moved.linear, moved.angular)
        odom = PlanarState(self.odom.x, self.odom.y, self.odom.yaw, self.odom.linear, self.odom.angular)
        return StepOutput(t1, truth, odom, moved.collided, scans, images, reads, battery)

    # ------------------------------------------------------------------ health
    def health(self, rtf_target=None, rtf_measured=None):
        """Diagnostic statuses as (name, level, message, {key: value}) tuples, for /diagnostics."""
        out = []
        clock = {"sim_time_s": f"{self.t_s:.2f}", "step_s": f"{self.config.step_s:g}"}
        level, msg = OK, "running"
        if rtf_target is not None:
            clock["rtf_target"] = f"{rtf_target:g}"
            clock["rtf_measured"] = f"{rtf_measured or 0.0:.2f}"
            if rtf_target > 0 and rtf_measured and rtf_measured < 0.8 * rtf_target:
                level, msg = WARN, f"real-time factor {rtf_measured:.1f} below the target {rtf_target:g}"
        out.append(("clock", level, msg, clock))
        base = {"x": f"{self.base.x:.3f}", "y": f"{self.base.y:.3f}", "yaw": f"{self.base.yaw:.3f}",
                "collisions": str(self.base.collisions), "clearance_m": f"{self.base_clearance():.3f}"}
        level, msg = OK, "ok"
        if self.last_collision and self.t_s - self.last_collision[0] < 2.0:
            t, x, y = self.last_collision
            level, msg = WARN, f"collision: stopped before an obstacle at ({x:.2f}, {y:.2f}), t={t:.2f} s"
        out.append(("base", level, msg, base))
        b = self.battery.reading()
        level = ERROR if b.percentage < 0.05 else WARN if b.percentage < 0.2 else OK
        out.append(("battery", level, f"{100 * b.percentage:.1f} %",
                    {"voltage_v": f"{b.voltage_v:.2f}", "current_a": f"{b.current_a:.2f}",
                     "drain_factor": f"{self.battery.drain_factor:g}"}))
        cam = {"images": str(self.images_total), "rate_hz": f"{self.config.camera.rate_hz:g}",
               "marker_in_view": self.last_payload or ""}
        if self.faults.camera_failed:
            out.append(("camera", ERROR, "camera failed (injected fault): no images", cam))
        else:
            out.append(("camera", OK, "streaming" if self.config.camera.rate_hz > 0 else "disabled", cam))
        for r in self.readers:
            vals = {"reads": str(self.reads_total[r])}
            if self.rfid is None:
                out.append((f"rfid {r}", WARN, "no RFID model loaded", vals))
            elif r in self.faults.disconnected_readers:
                out.append((f"rfid {r}", ERROR, "disconnected (injected fault)", vals))
            else:
                out.append((f"rfid {r}", OK, "connected", vals))
        active = self.faults.active()
        out.append(("faults", WARN if active else OK, ", ".join(active) or "none", {}))
        return out
