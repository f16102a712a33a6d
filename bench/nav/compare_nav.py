"""Side by side: demo runs with the simulator's stand-ins and with the real navigation nodes (issue 21).

    tools/run python -m advanrobot_bringup.demo --out out/nav_compare/standins
    make demo NAV=real   # or: tools/run python -m advanrobot_bringup.demo --nav real --out out/nav_compare/real
    tools/run python bench/nav/compare_nav.py out/nav_compare/standins out/nav_compare/real [--json out.json]

Reads what every demo run writes, whichever nodes ran (also for a failed run): nav.json (the mission's per-zone
result: outcome, items, waypoints reached / passed / skipped, distance, time; the map frame's pose in the world),
nav_trace.csv (each amcl pose of the inventory with the ground truth at its stamp) and, when the run got that far,
summary.json (accuracy per zone against the world's ground truth). Prints one column per run.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from advanrobot_bringup import navtrace


def load_run(path):
    """The numbers of one demo run folder; raises SystemExit naming a folder that is no demo run."""
    path = Path(path)
    if not (path / "nav.json").is_file():
        raise SystemExit(f"compare_nav: {path} has no nav.json (not a demo run folder, or the demo stopped before "
                         "its recognition started)")
    nav = json.loads((path / "nav.json").read_text())
    summary = json.loads((path / "summary.json").read_text()) if (path / "summary.json").is_file() else None
    rows = navtrace.read_trace(path / "nav_trace.csv") if (path / "nav_trace.csv").is_file() else []
    origin = nav.get("map_in_world")
    loc = navtrace.error_stats(rows, origin) if origin is not None else {"n": 0}
    mission = nav.get("mission") or {}
    zones = mission.get("zones") or []
    return {
        "run": path.name, "nav": nav.get("nav", "?"), "completed": summary is not None,
        "mission_message": mission.get("message", "no mission result"),
        "items": mission.get("items"), "sim_time_s": mission.get("duration_s"), "distance_m": mission.get("distance_m"),
        "zones": {z["zone"]: {k: z[k] for k in ("status", "selected", "items", "waypoints_total",
                                                "waypoints_reached", "waypoints_passed", "waypoints_skipped",
                                                "distance_m", "duration_s", "message")} for z in zones},
        "accuracy": (summary or {}).get("accuracy", {}),
        "map_in_world": origin, "localization_error": loc,
    }


def _fmt(v, spec):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return format(v, spec)


def table(runs):
    """The side-by-side table as lines of text."""
    zones = list(dict.fromkeys(z for r in runs for z in r["zones"]))
    lines = [("", [r["run"] for r in runs]), ("navigation", [r["nav"] for r in runs]),
             ("demo completed", ["yes" if r["completed"] else "NO" for r in runs])]
    for z in zones:
        cells_status, cells_items, cells_wp = [], [], []
        for r in runs:
            s = r["zones"].get(z)
            acc = r["accuracy"].get(z)
            cells_status.append(s["status"] if s else "-")
            cells_items.append("-" if not s else f"{s['items']}" + (f" ({100 * acc:.1f} %)" if acc is not None else ""))
            cells_wp.append("-" if not s else f"{s['waypoints_skipped']} of {s['waypoints_total']} "
                                              f"(reached {s['waypoints_reached']}, passed {s['waypoints_passed']})")
        lines += [(f"{z} outcome", cells_status), (f"{z} items (accuracy)", cells_items),
                  (f"{z} waypoints skipped", cells_wp)]
    lines += [("items (mission)", [_fmt(r["items"], "d") for r in runs]),
              ("distance [m]", [_fmt(r["distance_m"], ".1f") for r in runs]),
              ("sim time [s]", [_fmt(r["sim_time_s"], ".0f") for r in runs]),
              ("amcl poses compared", [str(r["localization_error"].get("n", 0)) for r in runs]),
              ("amcl error mean [m]", [_fmt(r["localization_error"].get("mean_m"), ".3f") for r in runs]),
              ("amcl error p95 [m]", [_fmt(r["localization_error"].get("p95_m"), ".3f") for r in runs]),
              ("amcl yaw error p95 [rad]", [_fmt(r["localization_error"].get("yaw_p95_rad"), ".3f") for r in runs]),
              ("map frame in world (x, y, yaw)",
               ["-" if r["map_in_world"] is None else "({:.2f}, {:.2f}, {:.2f})".format(*r["map_in_world"])
                for r in runs]),
              ("mission message", [r["mission_message"][:70] for r in runs])]
    w0 = max(len(k) for k, _ in lines)
    widths = [max(len(cells[i]) for _, cells in lines) for i in range(len(runs))]
    return [f"{k:<{w0}}  " + "  ".join(f"{c:<{widths[i]}}" for i, c in enumerate(cells)) for k, cells in lines]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="demo output folders (--out of python -m advanrobot_bringup.demo)")
    p.add_argument("--json", default="", help="also write the numbers here")
    args = p.parse_args(argv)
    runs = [load_run(r) for r in args.runs]
    print("\n".join(table(runs)))
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
