#!/usr/bin/env python3
"""Calibration bench of the simulated RFID readers on library_aisle, without ROS (thesis Table 5.4).

Scripts base trajectories along the aisle (A: cruise at 0.3 m/s without stopping; B: stop while new
tags appear; C: stop and twist; when to stop and how to twist are rfid_driven_nav's own NavControl and
TwistGenerator with the node's config yaml, Table 5.3), composes the 12 antenna poses from config/robot.yaml, calls
RfidSimulator.step() and compares the EPCs read with the world's ground truth (zone 'aisle'). Each run
draws its own world radio (seed) and its own small path errors, like a real base that never retraces a
line exactly. Prints a table laid out like Table 5.4 (mean, max, min accuracy after each pass) and, for every
accuracy and time, its mean and range over the runs (seeds seed .. seed+runs-1; at least 5 for a result that is
quoted, issue 20 item 5), and writes out/bench/sim_rfid.json: accuracy per pass and scenario, the inventory's
simulated time and time stopped, reads per tag, CPU time per step, each as mean/min/max, and every run.
Calibrate against these aggregate figures only, never per tag.

    tools/run python bench/sim_rfid.py [--scenarios A,B,C] [--passes 2] [--runs 5] [--seed 1] [--set key=value ...]
"""
import argparse
import datetime
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from advanrobot_sim.rfid_model import RfidConfig
from advanrobot_sim.rfid_scenarios import PATH_OFFSET_STD_M, PATH_WOBBLE_M, THESIS_TABLE_5_4, calibration_run


def one_run(job):
    """One scenario, one seed: accuracy after each pass and the cost of the model."""
    world_name, zone_name, scen, passes, seed, overrides, path = job
    run = calibration_run(scen, seed, passes, overrides, world_name, zone_name, path[0], path[1])
    run["pass1_reads_per_tag"] = _count_shape(list(run.pop("reads_per_tag_per_pass")[0].values()))
    return run


def _count_shape(counts):
    """Shape of the reads per tag in pass 1 (docs/rfid_model.md, "Read statistics": is the tail heavy?)."""
    from scipy.stats import skew

    c = np.asarray(counts, dtype=float)
    if c.size < 3:
        return {"tags": int(c.size)}
    p50, p90, p99 = np.percentile(c, [50, 90, 99])
    return {"tags": int(c.size), "median": float(p50), "p90": float(p90), "p99": float(p99), "max": float(c.max()),
            "skewness": round(float(skew(c)), 3)}


def _spread(values):
    """Mean, min and max of one figure over the runs (a result is quoted with its range, issue 20 item 5)."""
    v = np.asarray(values, dtype=float)
    return {"mean": round(float(v.mean()), 3), "min": round(float(v.min()), 3), "max": round(float(v.max()), 3)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--world", default="library_aisle")
    ap.add_argument("--zone", default="aisle")
    ap.add_argument("--scenarios", default="A,B,C")
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--runs", type=int, default=5, help="runs per scenario (seeds seed .. seed+runs-1)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2, help="parallel processes")
    ap.add_argument("--path-offset-std", type=float, default=PATH_OFFSET_STD_M,
                    help="lateral offset of each pass, std [m]")
    ap.add_argument("--path-wobble", type=float, default=PATH_WOBBLE_M, help="amplitude of the path's slow weave [m]")
    ap.add_argument("--set", action="append", default=[], help="RfidConfig override key=value (JSON value)")
    ap.add_argument("--out", default=os.path.join("out", "bench", "sim_rfid.json"))
    args = ap.parse_args(argv)
    overrides = {}
    for kv in args.set:
        key, _, value = kv.partition("=")
        overrides[key] = json.loads(value)
    RfidConfig.from_dict(overrides)  # refuse a bad override before starting any run
    scenarios = args.scenarios.split(",")
    jobs = [(args.world, args.zone, s, args.passes, args.seed + k, overrides,
             (args.path_offset_std, args.path_wobble)) for s in scenarios for k in range(args.runs)]
    with ProcessPoolExecutor(max(1, args.jobs)) as ex:
        runs = list(ex.map(one_run, jobs))
    summary = []
    print(f"{'conf':4} {'pass':>4} {'mean(Acc)':>9} {'max':>6} {'min':>6} {'thesis':>7}   "
          f"{'sim s (min-max)':>17} {'stopped s (min-max)':>19} {'reads/tag':>9} {'cpu ms/step':>11}")
    for s in scenarios:
        rs = [r for r in runs if r["scenario"] == s]
        acc = np.array([r["accuracy_pct_per_pass"] for r in rs])
        thesis = THESIS_TABLE_5_4.get(s, [])
        spread = {k: _spread([r[k] for r in rs]) for k in ("sim_time_s", "stopped_s", "reads_per_tag",
                                                            "cpu_ms_per_step")}
        for p in range(args.passes):
            ref = f"{thesis[p]:7.1f}" if p < len(thesis) else f"{'-':>7}"
            extra = ""
            if p == 0:
                t, st = spread["sim_time_s"], spread["stopped_s"]
                extra = (f"   {t['mean']:5.0f} ({t['min']:.0f}-{t['max']:.0f}) {st['mean']:8.0f} ({st['min']:.0f}-"
                         f"{st['max']:.0f}) {spread['reads_per_tag']['mean']:9.2f} "
                         f"{spread['cpu_ms_per_step']['mean']:11.2f}")
            print(f"{s if p == 0 else '':4} {p + 1:4d} {acc[:, p].mean():9.2f} {acc[:, p].max():6.2f} "
                  f"{acc[:, p].min():6.2f} {ref}{extra}")
        summary.append({"scenario": s, "runs": len(rs), "seeds": [r["seed"] for r in rs],
                        "mean_pct_per_pass": [round(float(v), 2) for v in acc.mean(axis=0)],
                        "max_pct_per_pass": [round(float(v), 2) for v in acc.max(axis=0)],
                        "min_pct_per_pass": [round(float(v), 2) for v in acc.min(axis=0)],
                        "thesis_mean_pct_per_pass": thesis[:args.passes],
                        "mean_sim_time_s": spread["sim_time_s"]["mean"],
                        "mean_reads_per_tag": spread["reads_per_tag"]["mean"],
                        "mean_cpu_ms_per_step": spread["cpu_ms_per_step"]["mean"],
                        "sim_time_s": spread["sim_time_s"], "stopped_s": spread["stopped_s"],
                        "reads_per_tag": spread["reads_per_tag"], "cpu_ms_per_step": spread["cpu_ms_per_step"],
                        "pass1_reads_per_tag": {k: _spread([r["pass1_reads_per_tag"][k] for r in rs])
                                                for k in ("median", "p99", "skewness")
                                                if all(k in r["pass1_reads_per_tag"] for r in rs)}})
    for sc in summary:
        shape = sc["pass1_reads_per_tag"]
        if shape:
            print(f"{sc['scenario']}: reads per tag in pass 1 (mean over runs): median {shape['median']['mean']:.1f}, "
                  f"99th percentile {shape['p99']['mean']:.1f}, skewness {shape['skewness']['mean']:.2f}")
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        command = "tools/run python bench/sim_rfid.py " + " ".join(argv or sys.argv[1:])
        json.dump({"bench": "sim_rfid", "command": command,
                   "when": datetime.datetime.utcnow().isoformat(timespec="seconds"),
                   "load_average": [round(v, 2) for v in os.getloadavg()],
                   "world": args.world, "zone": args.zone, "seed": args.seed, "runs": args.runs,
                   "path_offset_std_m": args.path_offset_std, "path_wobble_m": args.path_wobble,
                   "config_overrides": overrides, "summary": summary, "runs_detail": runs}, f, indent=2)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
