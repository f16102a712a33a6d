#!/usr/bin/env python3
"""Record simulated inventory rounds of the `library_full` world as bags for rfid_location's bench.

The robot follows a scripted boustrophedon through the four aisles (straight passes, turns in place at the
aisle ends); the simulator's RFID model (advanrobot_sim.rfid_model, session S1 as in §6.1) produces the reads.
The bag has /rfid/reads, /tf (map->odom, odom->base_footprint), /tf_static (the robot's frames from
config/robot.yaml) and /amcl_pose; a ground-truth CSV comes with it. This script lives outside the package so
that rfid_location never imports advanrobot_sim.

    tools/run python bench/location/make_library_full_bags.py --out out/bench/location/data
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np
from scipy.spatial.transform import Rotation

HERE = os.path.dirname(os.path.abspath(__file__))
TOP = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path[:0] = [os.path.join(TOP, "src", "advanrobot_sim", "src"), os.path.join(TOP, "src", "rfid_location", "src")]

from advanrobot_sim.rfid_model import AntennaPort, RfidConfig, RfidSimulator  # noqa: E402
from advanrobot_sim.robot_model import RobotModel  # noqa: E402
from advanrobot_sim.world import load_world  # noqa: E402
from rfid_location.bag import BagWriter  # noqa: E402
from rfid_location.data import GroundTruth, save_ground_truth  # noqa: E402
from rfid_location.transforms import quat_from_yaw  # noqa: E402

AISLES_Y_M = (1.2, 2.925, 4.65, 6.375)   # aisle centre lines of library_full [m]
X_ENDS_M = (-0.8, 5.3)                   # beyond the racks' ends (racks span x 0 .. 4.5 m)
MAP_TO_ODOM = (0.3, -0.1, 0.02)          # a fixed odometry drift (x, y [m], yaw [rad])


def waypoints(reverse=False):
    """Corner poses (x, y, yaw) of the boustrophedon; `reverse` starts from the last aisle."""
    aisles = list(AISLES_Y_M)[::-1] if reverse else list(AISLES_Y_M)
    pts = []
    for k, y in enumerate(aisles):
        xs = X_ENDS_M if k % 2 == 0 else X_ENDS_M[::-1]
        yaw = 0.0 if xs[0] < xs[1] else math.pi
        pts += [(xs[0], y, yaw), (xs[1], y, yaw)]
    return pts


def trajectory(points, speed_mps, turn_rps, dt_s=0.05):
    """Stamps [s] and poses (x, y, yaw) along `points`: rotate in place towards each next point, then drive."""
    t, x, y, yaw = [0.0], [points[0][0]], [points[0][1]], [points[0][2]]

    def add(nx, ny, nyaw, duration):
        steps = max(1, int(math.ceil(duration / dt_s)))
        for i in range(1, steps + 1):
            t.append(t[-1] + duration / steps)
            x.append(x[-1] + (nx - x[-1]) / (steps - i + 1))
            y.append(y[-1] + (ny - y[-1]) / (steps - i + 1))
            yaw.append(yaw[-1] + (nyaw - yaw[-1]) / (steps - i + 1))

    for px, py, pyaw in points[1:]:
        heading = math.atan2(py - y[-1], px - x[-1])
        dyaw = (heading - yaw[-1] + math.pi) % (2 * math.pi) - math.pi
        if abs(dyaw) > 1e-6:
            add(x[-1], y[-1], yaw[-1] + dyaw, abs(dyaw) / turn_rps)
        dist = math.hypot(px - x[-1], py - y[-1])
        add(px, py, yaw[-1], dist / speed_mps)
        dyaw = (pyaw - yaw[-1] + math.pi) % (2 * math.pi) - math.pi
        if abs(dyaw) > 1e-6:
            add(x[-1], y[-1], yaw[-1] + dyaw, abs(dyaw) / turn_rps)
    add(x[-1], y[-1], yaw[-1], 1.0)  # hold the last pose so that the last reads have poses on both sides
    return np.array(t), np.array(x), np.array(y), np.array(yaw)


def record(world, robot, bag_path, seed, reverse, speed_mps, session, step_s, t0_s=1_700_000_000.0):
    ports = [AntennaPort(a.reader, a.port, a.frame) for a in robot.antennas]
    sim = RfidSimulator(world, ports, RfidConfig(session=session), seed=seed)
    ts, xs, ys, yaws = trajectory(waypoints(reverse), speed_mps, 0.6)
    mo = np.array(MAP_TO_ODOM)
    c, s = math.cos(mo[2]), math.sin(mo[2])
    statics = [(f.parent, f.frame, f.xyz, Rotation.from_euler("xyz", f.rpy).as_quat()) for f in robot.frames]
    n_reads = 0
    wall = time.time()
    with BagWriter(bag_path) as w:
        w.write_static(t0_s, statics)
        for k, t in enumerate(ts):
            dx, dy = xs[k] - mo[0], ys[k] - mo[1]
            odom_xy = (c * dx + s * dy, -s * dx + c * dy, 0.0)
            tf = [("odom", "base_footprint", odom_xy, quat_from_yaw(yaws[k] - mo[2])[0])]
            if k % 2 == 0:
                tf.append(("map", "odom", (mo[0], mo[1], 0.0), quat_from_yaw(mo[2])[0]))
            w.write_tf(t0_s + t, tf)
            if k % 10 == 0:
                w.write_amcl(t0_s + t, (xs[k], ys[k], 0.0), quat_from_yaw(yaws[k])[0])
        t = 0.0
        end = ts[-1] - 1.0
        while t < end:
            tm = t + step_s / 2
            px, py = np.interp(tm, ts, xs), np.interp(tm, ts, ys)
            pyaw = np.interp(tm, ts, np.unwrap(yaws))
            reads = sim.step(t, step_s, robot.antenna_poses(px, py, pyaw))
            if reads:
                w.write_reads(t0_s + t + step_s, [(t0_s + r.stamp_s, r.epc, r.reader, r.port, r.frame, r.rssi_dbm,
                                                   r.phase_rad, r.frequency_khz) for r in reads])
                n_reads += len(reads)
            t += step_s
    st = sim.stats()
    return {"bag": bag_path, "reads": n_reads, "tags_read": st["tags_read"], "tags": st["tags"],
            "sim_s": float(end), "wall_s": round(time.time() - wall, 1), "session": session, "seed": seed}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(TOP, "out", "bench", "location", "data"))
    ap.add_argument("--world", default="library_full")
    ap.add_argument("--speed", type=float, default=0.25, help="linear speed along the aisles [m/s]")
    ap.add_argument("--step", type=float, default=0.25, help="simulation step [s]")
    ap.add_argument("--session", default="S1")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    world = load_world(args.world)
    robot = RobotModel.from_yaml()
    gt = GroundTruth(np.array([i.epc for i in world.items]), world.item_positions(),
                     np.array([i.block for i in world.items]), np.array([i.reference for i in world.items]))
    save_ground_truth(gt, os.path.join(args.out, f"{args.world}_ground_truth.csv"))
    for name, seed, reverse in (("inventory", 1, False), ("training", 2, True)):
        s = record(world, robot, os.path.join(args.out, f"{args.world}_{name}.bag"), seed, reverse, args.speed,
                   args.session, args.step)
        print(s, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
