"""Offline screening of threshold policies, without ROS (a quick stand-in for experiment_nav.py).

    tools/run python bench/nav/offline_nav.py [--world library_aisle|mixed_zones] [--runs 2] [--passes 2]
        [--seed 0] [--jobs 1] [--out F.json] POLICY ...

Every zone of the world is inventoried in turn (a new inventory per zone) with `passes` passes along its
start→end line; the table gives the whole world (accuracy over all zones' items, time summed), and the JSON
each zone too. `mixed_zones` is three 5 m aisles of different density built here (books, apparel, boxes).

POLICY is `a,b` (a fixed pair th_twist,th_journey), `A` (no control) or `auto[:fraction[:ratio]]`, each
optionally followed by `@amplitude` (the twist's amplitude [rad], e.g. `1,0@0.7`). The simulator's
RFID model (advanrobot_sim.rfid_model) is stepped in-process every 50 ms; rfid_driven_nav's own logic
(NavControl, AutoThresholds, TwistGenerator) decides; the base is scripted: it cruises at 0.3 m/s along the
aisle centre line (with a per-pass lateral offset of σ 5 cm and a 3 cm weave, as bench/sim_rfid.py), stops
dead in TWIST and turns by the twist's yaw offset. No move_base, amcl, acceleration limits, turnarounds or
message latency: the durations are shorter than in the ROS experiment and only the ranking of policies is
meant to carry over. Used to choose the automatic mode's defaults before the (slow) ROS runs.
"""
import argparse
import json
import math
import pathlib
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
WORLD = "library_aisle"
SPEED_M_S, DT_S = 0.3, 0.05


def parse_policy(text):
    """'A' | 'a,b' | 'auto[:fraction[:ratio]]', optionally '@amplitude' -> NavConfig keyword arguments."""
    text, _, amplitude = text.partition("@")
    if amplitude:
        return {**parse_policy(text), "twist_amplitude_rad": float(amplitude)}
    if text == "A":
        return {"enabled": False}
    if text.startswith("auto"):
        parts = text.split(":")
        kw = {"threshold_mode": "auto"}
        if len(parts) > 1:
            kw["auto_twist_fraction"] = float(parts[1])
        if len(parts) > 2:
            kw["auto_journey_ratio"] = float(parts[2])
        return kw
    a, b = (float(v) for v in text.split(","))
    return {"th_twist": a, "th_journey": b}


def mixed_zones_world():
    """Three 5 m aisles of different density, one zone each (the automatic mode's case: §5.2.3 notes that the best
    thresholds change from place to place). Built here for the bench, not shipped: books at library_aisle's 260
    items/m² (Table 5.2), folded apparel at about a third of that, and a sparse aisle of boxes."""
    from advanrobot_sim import worldgen

    aisle, depth, length, gap = 1.05, 0.675, 5.0, 1.0
    plan = (("books_dense", (("books", 1.0),), 3115), ("apparel_mid", (("apparel", 1.0),), 1000),
            ("boxes_sparse", (("cardboard", 0.6), ("plastic", 0.4)), 240))
    sections, zones = [], []
    pitch = 2 * depth + aisle + gap
    for k, (name, materials, count) in enumerate(plan):
        y0 = k * pitch
        sections.append(worldgen.SectionSpec(
            prefix="MDB"[k], origin=(0.0, y0), n_racks=2, rack_length=length, rack_depth=depth, rack_height=2.2,
            shelf_heights=worldgen.LIBRARY_SHELVES, aisle_width=aisle, item_count=count, materials=materials,
            zone=name, face_counts=(((0, "front"), count - count // 2), ((1, "back"), count // 2),
                                    ((0, "back"), 0), ((1, "front"), 0))))
        yc = sections[-1].aisle_center_y(0)
        zones.append(worldgen.ZoneSpec(name, start=(-0.8, yc, 0.0), end=(length + 0.8, yc, 0.0),
                                       area=worldgen._rect(0.0, y0, length, y0 + 2 * depth + aisle)))
    top = len(plan) * pitch - gap
    spec = worldgen.WorldSpec(name="mixed_zones", description=mixed_zones_world.__doc__.split(".")[0],
                              outline=worldgen._rect(-1.5, -0.5, length + 1.5, top + 0.5), sections=tuple(sections),
                              start_pose=zones[0].start, zones=tuple(zones), seed=7)
    return worldgen.generate(spec)


def load(world_name):
    from advanrobot_sim.world import load_world

    return mixed_zones_world() if world_name == "mixed_zones" else load_world(world_name)


def one_run(job):
    """One policy, one seed: every zone of the world in turn (a new inventory per zone, as the mission manager's
    ~reset), `passes` passes along each zone's start→end line."""
    from advanrobot_sim.rfid_model import RfidConfig, RfidSimulator
    from advanrobot_sim.rfid_scenarios import antenna_poses, robot_antennas
    from rfid_driven_nav.auto import AutoThresholds
    from rfid_driven_nav.config import NavConfig
    from rfid_driven_nav.control import NavControl, NavState
    from rfid_driven_nav.reads import Read
    from rfid_driven_nav.twist import TwistGenerator

    world_name, policy, passes, seed, *rest = job
    only_zone, keep_epcs = [*rest, None, False][:2]   # one zone of the world; return the EPCs found
    world = load(world_name)
    ports, mounts = robot_antennas()
    sim = RfidSimulator(world, ports, RfidConfig.from_dict({}), seed=seed)
    config = NavConfig(**parse_policy(policy))
    control = NavControl(config, 0.0)
    auto = AutoThresholds(config) if config.threshold_mode == "auto" else None
    twist = TwistGenerator(config.twist_amplitude_rad, config.twist_angular_speed_rad_s)
    rng = np.random.default_rng([seed, 11])
    t, twist_start = 0.0, 0.0
    zones = []
    for zone in world.zones:
        if only_zone is not None and zone.name != only_zone:
            continue
        if abs(zone.start.y - zone.end.y) > 1e-6:
            raise SystemExit(f"zone '{zone.name}' of {world_name}: start and end must share y (a straight aisle)")
        truth = {i.epc for i in world.items if i.zone == zone.name}
        control.reset(t)
        if auto is not None:
            auto.reset()
            control.reconfigure(config, t)
        t_zone, twist_total, rows = t, 0.0, []
        for p in range(passes):
            forward = p % 2 == 0
            x = zone.start.x if forward else zone.end.x
            goal = zone.end.x if forward else zone.start.x
            direction = 1.0 if forward else -1.0
            offset = 0.05 * float(rng.standard_normal())
            phase = float(rng.uniform(0, 2 * math.pi))
            while (goal - x) * direction > 0:
                y = zone.start.y + offset + 0.03 * math.sin(math.pi * x + phase)
                heading = 0.0 if forward else math.pi
                twisting = control.state == NavState.TWIST
                if twisting and config.twist_enabled:
                    heading += twist.yaw_offset(t - twist_start)
                out = sim.step(t, DT_S, antenna_poses(mounts, x, y, heading))
                t += DT_S
                _new, change = control.process([Read(r.epc, r.stamp_s) for r in out], t, batch_stamp_s=t)
                change = control.tick(t) or change
                if auto is not None:
                    pair = auto.observe(t, x, y, control.inventory_size, control.state == NavState.TWIST)
                    if pair != (control.config.th_twist, control.config.th_journey):
                        control.reconfigure(control.config.replace(th_twist=pair[0], th_journey=pair[1]), t)
                if control.state == NavState.TWIST:
                    if not twisting:
                        twist_start = t
                    twist_total += DT_S
                else:
                    x += direction * SPEED_M_S * DT_S
            found = {e for e in truth if e in control}
            rows.append({"pass": p + 1, "accuracy": len(found) / len(truth), "found": len(found),
                         "items": len(truth), "time_s": t - t_zone, "twist_s": twist_total})
        zones.append({"zone": zone.name, "passes": rows,
                      "pair_at_end": [control.config.th_twist, control.config.th_journey]})
        if keep_epcs:
            zones[-1]["epcs"] = sorted(e for e in truth if e in control)
            zones[-1]["truth"] = len(truth)
    # the whole world after each pass: items found in their own zone's inventory, time summed over the zones
    total = [{"pass": p + 1, "accuracy": sum(z["passes"][p]["found"] for z in zones)
              / sum(z["passes"][p]["items"] for z in zones),
              "time_s": sum(z["passes"][p]["time_s"] for z in zones),
              "twist_s": sum(z["passes"][p]["twist_s"] for z in zones)} for p in range(passes)]
    return {"policy": policy, "seed": seed, "passes": total, "zones": zones}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+")
    ap.add_argument("--world", default=WORLD, help=f"a shipped world or 'mixed_zones' (default {WORLD})")
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default="", help="JSON file for the raw results (optional)")
    args = ap.parse_args()
    jobs = [(args.world, policy, args.passes, args.seed + k) for policy in args.policies for k in range(args.runs)]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(one_run, jobs))
    print("| policy | pass | mean Acc [%] | min Acc [%] | mean time [s] | mean twist [s] |")
    print("|---|---|---|---|---|---|")
    for policy in args.policies:
        runs = [r for r in results if r["policy"] == policy]
        for p in range(args.passes):
            acc = [100 * r["passes"][p]["accuracy"] for r in runs]
            print(f"| {policy} | {p + 1} | {statistics.mean(acc):.2f} | {min(acc):.2f} | "
                  f"{statistics.mean(r['passes'][p]['time_s'] for r in runs):.0f} | "
                  f"{statistics.mean(r['passes'][p]['twist_s'] for r in runs):.0f} |")
    zone_names = [z["zone"] for z in results[0]["zones"]]
    if len(zone_names) > 1:
        print(f"\nper zone after pass {args.passes}: mean Acc [%] / mean time [s] (items)")
        print("| policy | " + " | ".join(zone_names) + " |")
        print("|---|" + "---|" * len(zone_names))
        for policy in args.policies:
            runs = [r for r in results if r["policy"] == policy]
            cells = []
            for k in range(len(zone_names)):
                last = [r["zones"][k]["passes"][-1] for r in runs]
                cells.append(f"{statistics.mean(100 * z['accuracy'] for z in last):.2f} / "
                             f"{statistics.mean(z['time_s'] for z in last):.0f} ({last[0]['items']})")
            print(f"| {policy} | " + " | ".join(cells) + " |")
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps({"args": vars(args), "runs": results}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
