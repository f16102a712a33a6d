"""Offline drives of the RFID model without ROS: antenna poses from robot.yaml and scripted base motions.

Used by bench/sim_rfid.py (calibration against thesis Table 5.4) and by the unit tests. The base
follows a scripted trajectory; the stop-and-twist drive reacts to the rate of new identifications
the way Algorithm 2 (§4.3.2) does with thJourney = 0 and thTwist = 1 (Table 5.3, configurations B/C).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass

import numpy as np
import yaml

from .rfid_model import AntennaPort, RfidSimulator

TWIST_AMPLITUDE_RAD = 0.35  # ±20° twists, as rfid_driven_nav's default twist_amplitude_rad (§4.3.2)
ROBOT_YAML = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "config", "robot.yaml"))


def robot_antennas(path=ROBOT_YAML):
    """(ports, mounts): the antenna ports of robot.yaml and each antenna frame's 4x4 pose in base_footprint."""
    with open(path) as f:
        cfg = yaml.safe_load(f)
    offset = float(cfg["antenna_offset"])
    ports, mounts = [], {}
    for reader, plist in cfg["readers"].items():
        for p in plist:
            ports.append(AntennaPort(reader=str(reader), port=int(p["port"]), frame=str(p["frame"])))
            left = p["side"] == "left"
            yaw = math.pi / 2 if left else -math.pi / 2  # boresight (+x) to the left (+y) or right (-y)
            m = np.eye(4)
            m[:3, :3] = _rot_z(yaw)
            m[:3, 3] = (0.0, offset if left else -offset, float(p["height"]))
            mounts[str(p["frame"])] = m
    return ports, mounts


def _rot_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def antenna_poses(mounts, x, y, yaw):
    """Antenna frame -> 4x4 antenna->world transform for the base at (x, y, yaw)."""
    base = np.eye(4)
    base[:3, :3] = _rot_z(yaw)
    base[:3, 3] = (x, y, 0.0)
    return {frame: base @ m for frame, m in mounts.items()}


@dataclass
class DriveResult:
    read_epcs_per_pass: list      # cumulative sets of EPCs read after each pass
    reads: int
    sim_time_s: float
    step_wall_s: float            # mean wall time of one step() call
    steps: int


def drive_passes(sim: RfidSimulator, mounts, x_from, x_to, y, passes=1, speed_m_s=0.3, dt_s=0.05,
                 stop_and_twist=False, twist=True, twist_amplitude_rad=TWIST_AMPLITUDE_RAD, twist_rate_rad_s=0.5,
                 window_s=1.0, th_twist=1.0, th_journey=0.0, t0_s=0.0, path_offset_std_m=0.0,
                 path_wobble_m=0.0, path_wobble_period_m=2.0, seed=0):
    """Drive back and forth along y = const between x_from and x_to, `passes` times; optionally stop (and twist).

    Stop rule (Algorithm 2 with Table 5.3's thresholds): stop when the new identifications over the last
    `window_s` reach th_twist per second; while stopped, twist ±twist_amplitude_rad if `twist`; resume when
    they fall to th_journey or below (and a twist has completed).

    A real base never retraces a line exactly: localization noise and the path follower's tracking error
    put each pass a few centimetres aside (`path_offset_std_m`, drawn per pass) and make it weave slowly
    (`path_wobble_m` amplitude over `path_wobble_period_m` of travel, random phase per pass). A few
    centimetres is a quarter wavelength, so a second pass meets other fading than the first (Table 5.4).
    """
    rng = np.random.default_rng([int(seed), 7])
    t = t0_s
    seen = set()
    new_times = []
    per_pass = []
    reads = 0
    wall = 0.0
    steps = 0
    for k in range(passes):
        forward = k % 2 == 0
        x = x_from if forward else x_to
        heading = 0.0 if forward else math.pi
        direction = 1.0 if forward else -1.0
        goal = x_to if forward else x_from
        stopped = False
        twist_phase = 0.0
        stop_time = 0.0
        offset = path_offset_std_m * float(rng.standard_normal())
        wobble_phase = float(rng.uniform(0.0, 2 * math.pi))
        k_wobble = 2 * math.pi / path_wobble_period_m
        while (goal - x) * direction > 0 or stopped:
            yaw = heading
            y_k = y + offset + path_wobble_m * math.sin(k_wobble * x + wobble_phase)
            if path_wobble_m > 0:  # the heading follows the weave
                yaw += math.atan(path_wobble_m * k_wobble * math.cos(k_wobble * x + wobble_phase))
            if stopped and twist:
                yaw += twist_amplitude_rad * math.sin(twist_phase)
            poses = antenna_poses(mounts, x, y_k, yaw)
            w0 = time.perf_counter()
            out = sim.step(t, dt_s, poses)
            wall += time.perf_counter() - w0
            steps += 1
            reads += len(out)
            for r in out:
                if r.epc not in seen:
                    seen.add(r.epc)
                    new_times.append(r.stamp_s)
            t += dt_s
            while new_times and new_times[0] < t - window_s:
                new_times.pop(0)
            rate = len(new_times) / window_s
            if stop_and_twist and not stopped and rate >= th_twist:
                stopped, twist_phase, stop_time = True, 0.0, 0.0
            elif stopped:
                stop_time += dt_s
                # one full twist cycle sweeps +A, -A and back; angular speed limited
                twist_phase += dt_s * twist_rate_rad_s / max(twist_amplitude_rad, 1e-6)
                full_cycle = (not twist) or twist_phase >= 2 * math.pi
                if rate <= th_journey and full_cycle and stop_time >= window_s:
                    stopped = False
            if not stopped:
                x += direction * speed_m_s * dt_s
        per_pass.append(set(seen))
    return DriveResult(per_pass, reads, t - t0_s, wall / max(steps, 1), steps)
