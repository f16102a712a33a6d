#!/usr/bin/env python3
"""Calibration bench of the simulated RFID readers on library_aisle, without ROS (thesis Table 5.4).

Scripts base trajectories along the aisle (A: cruise at 0.3 m/s without stopping; B: stop while new
tags appear; C: stop and twist ±15°), composes the 12 antenna poses from config/robot.yaml, calls
RfidSimulator.step() and compares the EPCs read with the world's ground truth (zone 'aisle').
Prints a table and writes out/bench/sim_rfid.json: accuracy per pass and scenario, reads per second
generated, CPU time per step. Calibrate against these aggregate figures only, never per tag.

    tools/run python bench/sim_rfid.py [--scenarios A,C] [--passes 2] [--seed 1] [--set key=value ...]
"""
import argparse
import json
import os
import sys
import time

from advanrobot_sim.rfid_model import RfidConfig, RfidSimulator
from advanrobot_sim.rfid_scenarios import drive_passes, robot_antennas
from advanrobot_sim.world import load_world

THESIS_TABLE_5_4 = {"A": [86.2, 96.4], "B": [97.3, 98.9], "C": [99.2, 99.6]}  # mean accuracy [%], passes 1, 2


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--world", default="library_aisle")
    ap.add_argument("--zone", default="aisle")
    ap.add_argument("--scenarios", default="A,C")
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], help="RfidConfig override key=value (JSON value)")
    ap.add_argument("--out", default=os.path.join("out", "bench", "sim_rfid.json"))
    args = ap.parse_args(argv)
    overrides = {}
    for kv in args.set:
        key, _, value = kv.partition("=")
        overrides[key] = json.loads(value)
    cfg = RfidConfig.from_dict(overrides)
    world = load_world(args.world)
    ports, mounts = robot_antennas()
    truth = {i.epc for i in world.items if i.zone == args.zone}
    zone = world.zone(args.zone)
    y = zone.start.y
    results = []
    for scen in args.scenarios.split(","):
        sim = RfidSimulator(world, ports, cfg, seed=args.seed)
        kw = {} if scen == "A" else {"stop_and_twist": True, "twist": scen == "C"}
        cpu0 = time.process_time()
        r = drive_passes(sim, mounts, zone.start.x, zone.end.x, y, passes=args.passes, **kw)
        cpu = time.process_time() - cpu0
        acc = [100.0 * len(s & truth) / len(truth) for s in r.read_epcs_per_pass]
        read = r.read_epcs_per_pass[-1]
        results.append({
            "scenario": scen, "accuracy_pct_per_pass": [round(a, 2) for a in acc],
            "thesis_pct_per_pass": THESIS_TABLE_5_4.get(scen), "sim_time_s": round(r.sim_time_s, 1),
            "reads": r.reads, "reads_per_s": round(r.reads / max(r.sim_time_s, 1e-9), 1),
            "reads_per_tag": round(r.reads / max(1, len(read)), 2), "other_tags_read": len(read - truth),
            "cpu_ms_per_step": round(1e3 * cpu / max(r.steps, 1), 3), "steps": r.steps,
            "real_time_factor_rfid_only": round(r.sim_time_s / max(cpu, 1e-9), 1)})
    print(f"{'scen':4} {'acc per pass [%]':22} {'thesis':14} {'sim s':>7} {'reads/s':>8} {'reads/tag':>9} "
          f"{'other':>6} {'cpu ms/step':>11} {'RTF':>6}")
    for x in results:
        print(f"{x['scenario']:4} {x['accuracy_pct_per_pass']!s:22} {x['thesis_pct_per_pass']!s:14} "
              f"{x['sim_time_s']:7.0f} {x['reads_per_s']:8.0f} {x['reads_per_tag']:9.2f} {x['other_tags_read']:6d} "
              f"{x['cpu_ms_per_step']:11.2f} {x['real_time_factor_rfid_only']:6.1f}")
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump({"world": args.world, "zone": args.zone, "tags_in_zone": len(truth), "seed": args.seed,
                   "config_overrides": overrides, "results": results}, f, indent=2)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
