"""Simulator benchmark (`make bench-sim`): real-time factor, reads per second and CPU share per world.

Bulk: the rospy-free core (advanrobot_sim.simulator) of each shipped world with 3 readers, driven by a
simple wall-avoiding policy at cruise speed, stepped as fast as it goes; the factor it reaches is
the ceiling of the ROS node (which adds message publication). The time per part (base, laser,
camera, RFID model) is measured by wrapping them. Then one short ROS run: `roslaunch advanrobot_sim
sim.launch world:=library_aisle rtf:=10` on a private master, driven with /teleop/cmd_vel (through the
twist_mux), with the factor the node reports on /diagnostics and the CPU share of its process. Prints a table and writes
out/bench/sim.json. A benchmark, never a test: nothing here fails on a timing.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import psutil

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # the workspace root, for tests.harness.master

from advanrobot_sim.robot_model import RobotModel  # noqa: E402
from advanrobot_sim.simulator import SimConfig, Simulator, build_rfid  # noqa: E402
from advanrobot_sim.world import known_worlds, load_world  # noqa: E402


class Timed:
    """Proxy that adds the wall time of calls to `method` of `obj` into `totals[key]`."""

    def __init__(self, obj, method, totals, key):
        self._obj, self._method, self._totals, self._key = obj, method, totals, key
        totals.setdefault(key, 0.0)

    def __getattr__(self, name):
        attr = getattr(self._obj, name)
        if name != self._method:
            return attr

        def timed(*a, **k):
            t0 = time.perf_counter()
            try:
                return attr(*a, **k)
            finally:
                self._totals[self._key] += time.perf_counter() - t0
        return timed


def drive_policy(out, laser_cfg, cruise_mps=0.3):
    """Cruise ahead; turn in place while something is closer than 0.7 m in the front ±30°."""
    if not out.scans:
        return cruise_mps, 0.0
    ranges = out.scans[-1][1]
    angles = laser_cfg.angle_min_rad + np.arange(len(ranges)) * laser_cfg.angle_increment_rad
    front = ranges[np.abs(angles) < 0.52]
    front = front[np.isfinite(front)]
    return (0.0, 0.8) if front.size and front.min() < 0.7 else (cruise_mps, 0.0)


def bench_core(world_name, sim_seconds, wall_limit_s, seed):
    world = load_world(world_name)
    robot = RobotModel.from_yaml()
    cfg = SimConfig.from_params({"world": world_name, "seed": seed, "rtf": 0.0})
    totals = {}
    rfid = build_rfid(world, robot, robot.readers, cfg.rfid, seed)
    sim = Simulator(world, robot, cfg, rfid=Timed(rfid, "step", totals, "rfid"))
    sim.laser = Timed(sim.laser, "scan", totals, "laser")
    sim.camera = Timed(sim.camera, "render", totals, "camera")
    proc = psutil.Process()
    cpu0, wall0 = proc.cpu_times(), time.perf_counter()
    reads = 0
    out = None
    while sim.t_s < sim_seconds and time.perf_counter() - wall0 < wall_limit_s:
        v, w = drive_policy(out, cfg.laser) if out is not None else (0.3, 0.0)
        sim.set_command(v, w)
        out = sim.step(want_images=True)
        reads += sum(len(r) for r in out.reads.values())
    wall = time.perf_counter() - wall0
    cpu1 = proc.cpu_times()
    cpu = (cpu1.user - cpu0.user) + (cpu1.system - cpu0.system)
    stats = rfid.stats()
    return {
        "world": world_name, "items": len(world.items), "readers": len(sim.readers), "sim_s": round(sim.t_s, 2),
        "wall_s": round(wall, 2), "rtf": round(sim.t_s / wall, 2) if wall else None,
        "reads_per_sim_s": round(reads / sim.t_s, 1) if sim.t_s else 0.0,
        "distinct_tags_read": stats.get("tags_read"), "cpu_share": round(cpu / wall, 2) if wall else None,
        # What one free core would reach: the machine is shared, so the wall-clock factor depends on the load.
        "rtf_per_cpu": round(sim.t_s / cpu, 2) if cpu else None,
        "ms_per_step": {k: round(1000 * v / max(1, round(sim.t_s / cfg.step_s)), 3) for k, v in totals.items()},
        "collision_stops": sim.base.collisions,
    }


def bench_ros(world_name, rtf, wall_s):
    """One ROS run of sim.launch on a private master; the node's own rtf report and its CPU share."""
    from tests.harness.master import PrivateMaster

    master = PrivateMaster().start()
    env = master.env()
    procs = []
    try:
        launch = master.spawn(["roslaunch", "advanrobot_sim", "sim.launch", f"world:={world_name}", f"rtf:={rtf}",
                               "start_pose:=[0.3, 0.0, 0.0]"], name="bench_sim")
        procs.append(launch)
        deadline = time.monotonic() + 60
        node = None
        while node is None and time.monotonic() < deadline:
            time.sleep(0.5)
            for p in psutil.Process(launch.pid).children(recursive=True):
                if any("nodes/simulator" in a or a.endswith("/simulator") for a in p.cmdline()):
                    node = p
        if node is None:
            return {"error": f"the simulator did not start:\n{launch.log_tail(20)}"}
        drive = master.spawn(["rostopic", "pub", "-r", "40", "/teleop/cmd_vel", "geometry_msgs/Twist",
                              "{linear: {x: 0.3}}"], name="bench_cmd_vel")
        procs.append(drive)
        time.sleep(3.0)
        try:
            node.cpu_percent(None)
            time.sleep(wall_s)
            cpu = node.cpu_percent(None) / 100.0
        except psutil.NoSuchProcess:
            return {"error": f"the simulator exited during the run:\n{launch.log_tail(20)}"}
        diag = subprocess.run(["rostopic", "echo", "-n", "1", "/diagnostics"], env=env, capture_output=True,
                              text=True, timeout=60).stdout
        m = re.search(r'key: "rtf_measured"\s+value: "([0-9.]+)"', diag)
        hz = subprocess.run(["timeout", "8", "rostopic", "hz", "-w", "20", "/rfid/reads"], env=env,
                            capture_output=True, text=True).stdout
        rates = re.findall(r"average rate: ([0-9.]+)", hz)
        return {"world": world_name, "rtf_target": rtf, "rtf_measured": float(m.group(1)) if m else None,
                "cpu_share": round(cpu, 2),
                "reads_msgs_per_sim_s": float(rates[-1]) if rates else None}
    finally:
        for p in reversed(procs):
            p.stop()
        master.stop()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--worlds", nargs="*", default=None, help="worlds to run (default: all shipped)")
    ap.add_argument("--sim-seconds", type=float, default=20.0, help="sim time per world [s]")
    ap.add_argument("--wall-limit", type=float, default=40.0, help="wall time limit per world [s]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ros-seconds", type=float, default=15.0, help="wall time of each ROS run [s]; 0 skips them")
    ap.add_argument("--ros-rtf", type=float, nargs="+", default=[10.0, 20.0],
                    help="real-time factors asked of sim.launch in the ROS runs (the issue's aim is 10; a higher "
                         "one shows the headroom)")
    ap.add_argument("--out", default=os.path.join("out", "bench", "sim.json"))
    args = ap.parse_args(argv)

    worlds = args.worlds or known_worlds()
    rows = []
    print(f"{'world':<15} {'items':>6} {'rtf':>6} {'rtf/cpu':>7} {'reads/s':>8} {'tags':>6} {'cpu':>5}  ms/step "
          "(rfid, laser, camera)")
    for name in worlds:
        r = bench_core(name, args.sim_seconds, args.wall_limit, args.seed)
        rows.append(r)
        ms = r["ms_per_step"]
        print(f"{name:<15} {r['items']:>6} {r['rtf']:>6} {r['rtf_per_cpu']!s:>7} {r['reads_per_sim_s']:>8} "
              f"{r['distinct_tags_read']!s:>6} "
              f"{r['cpu_share']:>5}  {ms.get('rfid', 0):.2f}, {ms.get('laser', 0):.2f}, {ms.get('camera', 0):.2f}"
              f"  ({r['sim_s']} s sim in {r['wall_s']} s)")
    ros = []
    for rtf in args.ros_rtf if args.ros_seconds > 0 else []:
        ros.append(bench_ros("library_aisle", rtf, args.ros_seconds))
        print(f"ROS run (sim.launch world:=library_aisle rtf:={rtf:g}, 3 readers, driving): {ros[-1]}")
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump({"core": rows, "ros": ros, "cpu_count": os.cpu_count(), "when": time.strftime("%Y-%m-%dT%H:%M:%S"),
                   "load_average": os.getloadavg()}, f, indent=2)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
