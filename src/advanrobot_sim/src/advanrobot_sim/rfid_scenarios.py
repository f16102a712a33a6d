"""Offline drives of the RFID model without ROS: antenna poses from robot.yaml and scripted base motions.

Used by bench/sim_rfid.py and bench/calibrate_rfid.py (calibration against thesis Table 5.4) and by the
tests. The base follows a scripted line along the aisle; when and how it stops and twists is decided by
rfid_driven_nav's own rospy-free logic (NavControl: Algorithm 2 of §4.3.2 with its safeguards;
TwistGenerator: the triangle twist) with the node's own parameters (rfid_driven_nav's config yaml), so the
calibration scenario drives the way the node does, not a second copy of it. Configurations A/B/C of
Table 5.3 are that yaml with the control off (A) or the twist off (B).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np
import yaml

from .rfid_model import AntennaPort, RfidSimulator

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
    stopped_s: float = 0.0        # time spent stopped in TWIST (twisting or not)
    stops: int = 0                # number of TWIST episodes
    reads_per_tag_per_pass: list = field(default_factory=list)  # {epc: reads} of each pass
    all_reads: list = field(default_factory=list)  # every SimRead, when drive_passes(keep_reads=True)


def node_nav_config(configuration="C", overrides=None):
    """rfid_driven_nav's NavConfig from the node's own config yaml, for configuration A, B or C of Table 5.3.

    A: the control disabled (cruise without stopping); B: stop without twisting; C: the yaml as shipped
    (th_twist 1, th_journey 0, twisting). `overrides` (a mapping of NavConfig names) is applied last.
    """
    import rospkg

    from rfid_driven_nav.config import NavConfig

    if configuration not in ("A", "B", "C"):
        raise ValueError(f"configuration must be A, B or C (thesis Table 5.3), got {configuration!r}")
    path = os.path.join(rospkg.RosPack().get_path("rfid_driven_nav"), "config", "rfid_driven_nav.yaml")
    with open(path) as f:
        values = yaml.safe_load(f) or {}
    if configuration == "A":
        values["enabled"] = False
    elif configuration == "B":
        values["twist_enabled"] = False
    values.update(overrides or {})
    return NavConfig.from_mapping(values)


def drive_passes(sim: RfidSimulator, mounts, x_from, x_to, y, passes=1, speed_m_s=0.3, dt_s=0.05, nav=None,
                 t0_s=0.0, path_offset_std_m=0.0, path_wobble_m=0.0, path_wobble_period_m=2.0, seed=0,
                 keep_reads=False):
    """Drive back and forth along y = const between x_from and x_to, `passes` times, under rfid_driven_nav's control.

    `nav` is a rfid_driven_nav NavConfig (see node_nav_config) or None for no control at all. Every step the
    reads go to NavControl.process (stamped, with the step's end as the batch stamp) and NavControl.tick
    runs its safeguards; in TWIST the base stops and, if twist_enabled, turns by TwistGenerator's yaw offset
    since the stop; in JOURNEY (or DISABLED) it advances at `speed_m_s`. All passes are one inventory, as in
    the thesis' tests: the inventory I and the window N carry over from pass to pass.

    A real base never retraces a line exactly: localization noise and the path follower's tracking error
    put each pass a few centimetres aside (`path_offset_std_m`, drawn per pass) and make it weave slowly
    (`path_wobble_m` amplitude over `path_wobble_period_m` of travel, random phase per pass). A few
    centimetres is a quarter wavelength, so a second pass meets other fading than the first (Table 5.4).
    `keep_reads` keeps every SimRead in the result (read statistics). Not modelled: move_base's accelerations
    and turnarounds, the turn back to the path after a twist that ended off the heading (the scripted base
    snaps back), message latency.
    """
    from rfid_driven_nav.control import NavControl, NavState
    from rfid_driven_nav.reads import Read
    from rfid_driven_nav.twist import TwistGenerator

    rng = np.random.default_rng([int(seed), 7])
    t = t0_s
    control = NavControl(nav, t) if nav is not None else None
    twist = TwistGenerator(nav.twist_amplitude_rad, nav.twist_angular_speed_rad_s) if nav is not None else None
    seen = set()
    per_pass, counts_per_pass, kept = [], [], []
    reads = 0
    wall = 0.0
    steps = 0
    stopped_s, stops, twist_start = 0.0, 0, t
    was_twist = False
    k_wobble = 2 * math.pi / path_wobble_period_m
    for k in range(passes):
        forward = k % 2 == 0
        x = x_from if forward else x_to
        heading = 0.0 if forward else math.pi
        direction = 1.0 if forward else -1.0
        goal = x_to if forward else x_from
        offset = path_offset_std_m * float(rng.standard_normal())
        wobble_phase = float(rng.uniform(0.0, 2 * math.pi))
        counts = {}
        while (goal - x) * direction > 0:
            in_twist = control is not None and control.state == NavState.TWIST
            if in_twist and not was_twist:
                twist_start, stops = t, stops + 1
            was_twist = in_twist
            yaw = heading
            y_k = y + offset + path_wobble_m * math.sin(k_wobble * x + wobble_phase)
            if path_wobble_m > 0:  # the heading follows the weave
                yaw += math.atan(path_wobble_m * k_wobble * math.cos(k_wobble * x + wobble_phase))
            if in_twist and nav.twist_enabled:
                yaw += twist.yaw_offset(t - twist_start)
            poses = antenna_poses(mounts, x, y_k, yaw)
            w0 = time.perf_counter()
            out = sim.step(t, dt_s, poses)
            wall += time.perf_counter() - w0
            steps += 1
            reads += len(out)
            if keep_reads:
                kept.extend(out)
            for r in out:
                seen.add(r.epc)
                counts[r.epc] = counts.get(r.epc, 0) + 1
            t += dt_s
            if control is not None:
                control.process([Read(r.epc, r.stamp_s) for r in out], t, batch_stamp_s=t)
                control.tick(t)
            if in_twist:
                stopped_s += dt_s
            else:
                x += direction * speed_m_s * dt_s
        per_pass.append(set(seen))
        counts_per_pass.append(counts)
    return DriveResult(per_pass, reads, t - t0_s, wall / max(steps, 1), steps, stopped_s, stops, counts_per_pass, kept)


#: Thesis Table 5.4: mean verified accuracy [%] after passes 1..4 of configurations A, B, C (7 tests each).
THESIS_TABLE_5_4 = {"A": [86.2, 96.4, 97.2, 97.7], "B": [97.3, 98.9, 99.1, 99.1], "C": [99.2, 99.6, 99.6, 99.7]}
#: The calibration scenario's path errors (see drive_passes): lateral offset std and weave amplitude [m].
PATH_OFFSET_STD_M = 0.05
PATH_WOBBLE_M = 0.03


def calibration_run(configuration, seed, passes=2, overrides=None, world_name="library_aisle", zone_name="aisle",
                    path_offset_std_m=PATH_OFFSET_STD_M, path_wobble_m=PATH_WOBBLE_M, world=None):
    """One run of the offline calibration scenario (thesis §5.2.2): configuration A, B or C on library_aisle.

    The robot of robot.yaml drives the zone's start→end line `passes` times under rfid_driven_nav's control
    (node_nav_config), with the RFID model built from RfidConfig.from_dict(overrides) and `seed` (the world's
    radio and the path errors). Returns a dict: accuracy [%] after each pass against the zone's ground truth,
    the model's cost, and reads per tag per pass (for the read statistics).
    """
    from .rfid_model import RfidConfig
    from .world import load_world

    world = load_world(world_name) if world is None else world
    ports, mounts = robot_antennas()
    truth = {i.epc for i in world.items if i.zone == zone_name}
    zone = world.zone(zone_name)
    sim = RfidSimulator(world, ports, RfidConfig.from_dict(dict(overrides or {})), seed=seed)
    cpu0 = time.process_time()
    r = drive_passes(sim, mounts, zone.start.x, zone.end.x, zone.start.y, passes=passes, seed=seed,
                     nav=node_nav_config(configuration), path_offset_std_m=path_offset_std_m,
                     path_wobble_m=path_wobble_m)
    cpu = time.process_time() - cpu0
    read = r.read_epcs_per_pass[-1]
    return {"scenario": configuration, "seed": seed,
            "accuracy_pct_per_pass": [round(100.0 * len(s & truth) / len(truth), 2) for s in r.read_epcs_per_pass],
            "sim_time_s": round(r.sim_time_s, 1), "stopped_s": round(r.stopped_s, 1), "stops": r.stops,
            "reads": r.reads, "reads_per_tag": round(r.reads / max(1, len(read)), 2),
            "other_tags_read": len(read - truth), "cpu_ms_per_step": round(1e3 * cpu / max(r.steps, 1), 3),
            "steps": r.steps, "real_time_factor_rfid_only": round(r.sim_time_s / max(cpu, 1e-9), 1),
            "reads_per_tag_per_pass": r.reads_per_tag_per_pass}
