#!/usr/bin/env python3
"""Record simulated inventory rounds of the `library_full` world as bags for rfid_location's bench.

The robot follows a boustrophedon through the four aisles (straight passes, turns in place at the aisle ends);
the simulator's RFID model (advanrobot_sim.rfid_model with its defaults, session S1 as in §6.1) produces the
reads. Two drives: `cruise` (constant speed, no stops: Table 5.3's configuration A) and `twist` (the thesis'
autonomous rounds: along the aisles the base stops while new books appear and twists, Algorithm 2 with
thJourney = 0 and thTwist = 1 per second as in configuration C; the drive reacts to the reads it gets).
The bag has /rfid/reads, /tf (map->odom, odom->base_footprint), /tf_static (the robot's frames from
config/robot.yaml) and /amcl_pose; a ground-truth CSV comes with it. The poses are the amcl stand-in's, with its
error model (advanrobot_sim.localization_standin.OfflineAmcl on the world's map, seeded with the round's seed; issue
19 item 5: "the localisation noise a real amcl has"): map->odom changes at amcl's updates as amcl's does, and
/amcl_pose is that estimate; `--amcl-noise-scale 0` records perfect poses. This script lives outside the package so
that rfid_location never imports advanrobot_sim.

    tools/run python bench/location/make_library_full_bags.py --out out/bench/location/data [--drive twist]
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

from advanrobot_sim.localization_standin import LocalizationConfig, OfflineAmcl  # noqa: E402
from advanrobot_sim.map_io import map_from_world  # noqa: E402
from advanrobot_sim.rfid_model import AntennaPort, RfidConfig, RfidSimulator  # noqa: E402
from advanrobot_sim.robot_model import RobotModel  # noqa: E402
from advanrobot_sim.se2 import compose, inverse  # noqa: E402
from advanrobot_sim.world import load_world  # noqa: E402
from rfid_location.bag import BagWriter  # noqa: E402
from rfid_location.data import GroundTruth, save_ground_truth  # noqa: E402
from rfid_location.transforms import quat_from_yaw  # noqa: E402

AISLES_Y_M = (1.2, 2.925, 4.65, 6.375)   # aisle centre lines of library_full [m]
X_ENDS_M = (-0.8, 5.3)                   # beyond the racks' ends (racks span x 0 .. 4.5 m)
MAP_TO_ODOM = (0.3, -0.1, 0.02)          # a fixed odometry drift (x, y [m], yaw [rad])
TWIST_AMPLITUDE_RAD = 0.35               # ±20° twists (rfid_driven_nav's default, §4.3.2)
TWIST_RATE_RPS = 0.5                     # angular speed of a twist [rad/s]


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


class StopAndTwist:
    """Closed-loop drive along the boustrophedon: Algorithm 2 (§4.3.2) with Table 5.3's configuration C.

    Along an aisle the base cruises at `speed_mps`; when the new identifications over the last `window_s`
    reach `th_twist` per second it stops and twists ±TWIST_AMPLITUDE_RAD, and resumes once they fall to
    `th_journey` or below after a full twist. Turns at the aisle ends are in place, without stops.
    """

    def __init__(self, points, speed_mps, turn_rps, th_twist=1.0, th_journey=0.0, window_s=1.0):
        self.points, self.speed, self.turn = points, speed_mps, turn_rps
        self.th_twist, self.th_journey, self.window = th_twist, th_journey, window_s
        self.x, self.y, self.yaw = points[0]
        self.seg = 1                        # index of the next corner
        self.along_aisle = False            # odd segments (corner 1->2, 3->4, ...) run along an aisle
        self.stopped, self.twist_phase, self.stop_time = False, 0.0, 0.0
        self.base_yaw = self.yaw

    def pose(self):
        yaw = self.base_yaw + (TWIST_AMPLITUDE_RAD * math.sin(self.twist_phase) if self.stopped else 0.0)
        return self.x, self.y, yaw

    def step(self, dt_s, new_rate):
        """Advance by dt_s given the rate of new identifications [1/s]; False at the end of the route."""
        if self.seg >= len(self.points):
            return False
        px, py, pyaw = self.points[self.seg]
        on_aisle = self.seg % 2 == 1
        if self.stopped:
            self.stop_time += dt_s
            self.twist_phase += dt_s * TWIST_RATE_RPS / TWIST_AMPLITUDE_RAD
            if new_rate <= self.th_journey and self.twist_phase >= 2 * math.pi and self.stop_time >= self.window:
                self.stopped = False
            return True
        dist = math.hypot(px - self.x, py - self.y)
        heading = math.atan2(py - self.y, px - self.x) if dist > 1e-6 else pyaw
        dyaw = (heading - self.base_yaw + math.pi) % (2 * math.pi) - math.pi
        if abs(dyaw) > 1e-6 and dist > 1e-6:
            self.base_yaw += math.copysign(min(abs(dyaw), self.turn * dt_s), dyaw)
            return True
        if on_aisle and new_rate >= self.th_twist and dist > 0.05:
            self.stopped, self.twist_phase, self.stop_time = True, 0.0, 0.0
            return True
        if dist > 1e-6:
            f = min(1.0, self.speed * dt_s / dist)
            self.x += f * (px - self.x)
            self.y += f * (py - self.y)
            return True
        dyaw = (pyaw - self.base_yaw + math.pi) % (2 * math.pi) - math.pi
        if abs(dyaw) > 1e-6:
            self.base_yaw += math.copysign(min(abs(dyaw), self.turn * dt_s), dyaw)
            return True
        self.seg += 1
        return self.step(dt_s, new_rate) if self.seg < len(self.points) else False


def _amcl(world, seed, noise_scale):
    """The amcl stand-in's estimate for this round (its error model seeded with the round's seed)."""
    return OfflineAmcl(map_from_world(world), LocalizationConfig(noise_scale=noise_scale), seed=seed)


def _poses(amcl, mo, x, y, yaw):
    """(odom->base, map->odom as amcl estimates it, amcl's pose) for the robot truly at (x, y, yaw) in the map."""
    odom = compose(inverse(tuple(mo)), (x, y, yaw))
    m2o = amcl.map_to_odom((x, y, yaw), odom)
    return odom, m2o, compose(m2o, odom)


def record_twist(world, robot, bag_path, seed, reverse, speed_mps, session, step_s, t0_s=1_700_000_000.0,
                 amcl_noise_scale=1.0):
    """A stop-and-twist round: the drive reacts to the reads, so poses and reads are written step by step."""
    ports = [AntennaPort(a.reader, a.port, a.frame) for a in robot.antennas]
    sim = RfidSimulator(world, ports, RfidConfig(session=session), seed=seed)
    drive = StopAndTwist(waypoints(reverse), speed_mps, 0.6)
    mo = np.array(MAP_TO_ODOM)
    amcl = _amcl(world, seed, amcl_noise_scale)
    statics = [(f.parent, f.frame, f.xyz, Rotation.from_euler("xyz", f.rpy).as_quat()) for f in robot.frames]
    seen, new_times = set(), []
    n_reads, t, k, rate = 0, 0.0, 0, 0.0
    wall = time.time()

    def write_pose(w, t, x, y, yaw):
        odom, m2o, est = _poses(amcl, mo, x, y, yaw)
        w.write_tf(t0_s + t, [("odom", "base_footprint", (odom[0], odom[1], 0.0), quat_from_yaw(odom[2])[0]),
                              ("map", "odom", (m2o[0], m2o[1], 0.0), quat_from_yaw(m2o[2])[0])])
        w.write_amcl(t0_s + t, (est[0], est[1], 0.0), quat_from_yaw(est[2])[0])

    with BagWriter(bag_path) as w:
        w.write_static(t0_s, statics)
        x0, y0, yaw0 = drive.pose()
        write_pose(w, t, x0, y0, yaw0)
        while drive.step(step_s, rate):
            x1, y1, yaw1 = drive.pose()
            # the sim sees the pose in the middle of the step, the bag the poses at its ends (interpolated)
            reads = sim.step(t, step_s, robot.antenna_poses((x0 + x1) / 2, (y0 + y1) / 2, (yaw0 + yaw1) / 2))
            t += step_s
            k += 1
            write_pose(w, t, x1, y1, yaw1)
            x0, y0, yaw0 = x1, y1, yaw1
            if reads:
                w.write_reads(t0_s + t, [(t0_s + r.stamp_s, r.epc, r.reader, r.port, r.frame, r.rssi_dbm,
                                          r.phase_rad, r.frequency_khz) for r in reads])
                n_reads += len(reads)
            for r in reads:
                if r.epc not in seen:
                    seen.add(r.epc)
                    new_times.append(r.stamp_s)
            new_times = [u for u in new_times if u >= t - drive.window]
            rate = len(new_times) / drive.window
        for _ in range(4):  # hold the last pose 1 s, so the last reads have poses on both sides
            t += 0.25
            write_pose(w, t, x0, y0, yaw0)
    st = sim.stats()
    return {"bag": bag_path, "drive": "twist", "reads": n_reads, "tags_read": st["tags_read"], "tags": st["tags"],
            "sim_s": round(t, 1), "wall_s": round(time.time() - wall, 1), "session": session, "seed": seed}


def record(world, robot, bag_path, seed, reverse, speed_mps, session, step_s, t0_s=1_700_000_000.0,
           amcl_noise_scale=1.0):
    ports = [AntennaPort(a.reader, a.port, a.frame) for a in robot.antennas]
    sim = RfidSimulator(world, ports, RfidConfig(session=session), seed=seed)
    ts, xs, ys, yaws = trajectory(waypoints(reverse), speed_mps, 0.6)
    mo = np.array(MAP_TO_ODOM)
    amcl = _amcl(world, seed, amcl_noise_scale)
    statics = [(f.parent, f.frame, f.xyz, Rotation.from_euler("xyz", f.rpy).as_quat()) for f in robot.frames]
    n_reads = 0
    wall = time.time()
    with BagWriter(bag_path) as w:
        w.write_static(t0_s, statics)
        for k, t in enumerate(ts):
            odom, m2o, est = _poses(amcl, mo, xs[k], ys[k], yaws[k])
            tf = [("odom", "base_footprint", (odom[0], odom[1], 0.0), quat_from_yaw(odom[2])[0])]
            if k % 2 == 0:
                tf.append(("map", "odom", (m2o[0], m2o[1], 0.0), quat_from_yaw(m2o[2])[0]))
            w.write_tf(t0_s + t, tf)
            if k % 10 == 0:
                w.write_amcl(t0_s + t, (est[0], est[1], 0.0), quat_from_yaw(est[2])[0])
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
    ap.add_argument("--drive", choices=("cruise", "twist"), default="cruise",
                    help="cruise: constant speed (configuration A); twist: stop and twist on new books (C)")
    ap.add_argument("--rounds", default="inventory,training", help="which rounds to record")
    ap.add_argument("--amcl-noise-scale", type=float, default=1.0,
                    help="scale of the amcl stand-in's error model on the recorded poses (0: perfect poses)")
    ap.add_argument("--seed", type=int, default=1,
                    help="seed of the inventory round (the training round: seed + 1); other seeds, other rounds")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    world = load_world(args.world)
    robot = RobotModel.from_yaml()
    gt = GroundTruth(np.array([i.epc for i in world.items]), world.item_positions(),
                     np.array([i.block for i in world.items]), np.array([i.reference for i in world.items]))
    save_ground_truth(gt, os.path.join(args.out, f"{args.world}_ground_truth.csv"))
    rec = record_twist if args.drive == "twist" else record
    for name, seed, reverse in (("inventory", args.seed, False), ("training", args.seed + 1, True)):
        if name not in args.rounds.split(","):
            continue
        s = rec(world, robot, os.path.join(args.out, f"{args.world}_{name}.bag"), seed, reverse, args.speed,
                args.session, args.step, amcl_noise_scale=args.amcl_noise_scale)
        print(s, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
