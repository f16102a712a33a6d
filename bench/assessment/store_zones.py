#!/usr/bin/env python3
"""End-to-end assessment of a simulated store inventory (issue 9): the store_zones world (thesis Table 5.8).

Builds, for the three zones of src/advanrobot_sim/worlds/store_zones.yaml:
  * a robot inventory, one task per zone, written to a task database with the documented schema
    (docs/ARCHITECTURE.md "File formats"). Two ways, said in the output and in meta.json:
      - "rfid_model" (default when advanrobot_sim.rfid_model imports): the base follows a scripted
        serpentine through every aisle it can enter (aisle width >= 0.70 m, the thesis robot's nominal
        navigation width, §5.3) and along the end corridors of the others, and RfidSimulator decides
        which tags are read, when, by which antenna;
      - "probability" (fallback, or --model probability): every item of the zone is read with a fixed
        per-zone probability (P_ROBOT below) at the time the base passes it; neighbours within 1 m of
        the zone with probability 0.3.
  * two synthetic handheld rounds per zone (an associate walking every aisle at 0.25 m/s; each item
    read with probability P_HANDHELD[zone]; the second round skips half an aisle, an oversight);
  * a perpetual inventory that diverges from the shelves (3 % of SKUs one unit too many, 2 % one too few);
  * the zones' product types and the layout (one row per aisle, from the racks), and the ground truth;
  * the manual verification of the alleged misses: a searcher finds an alleged miss when the shelf (the
    ground truth) holds more items of that SKU than the baseline, and reads it with probability 0.97.
Then runs `inventory-assessment assess` twice (before and after verification) and writes the report to
out/bench/assessment/ and a summary to out/bench/assessment.json.

Outside the inventory_assessment package on purpose: the package never imports the simulator.
Usage: tools/run python bench/assessment/store_zones.py [--model rfid_model|probability] [--quick]
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import os
import sqlite3
import sys
import time
from collections import Counter, defaultdict

import numpy as np
from matplotlib.path import Path

from inventory_assessment.cli import main as assessment_main
from inventory_assessment.epc import decode_epc

WORLD = "store_zones"
NEIGHBOUR_M = 2.0                     # items of other zones this close to a zone are simulated with it
NAV_WIDTH_M = 0.70                    # §5.3: the robot's nominal navigation width
ROBOT_SPEED_M_S = 0.5                 # cruise speed (robot.yaml's maximum)
DT_S = 0.25                           # simulation step = one antenna dwell
P_ROBOT = {"zone_a": 0.998, "zone_b": 0.996, "zone_c": 0.99}        # fallback model only
P_HANDHELD = {"zone_a": 0.990, "zone_b": 0.980, "zone_c": 0.965}   # Fig 5.9g: handheld falls from A to C
HANDHELD_SPEED_M_S = 0.25
P_READABLE = 0.97                      # share of found items whose label still reads (§5.1.1)


def zone_polygons(world):
    return {z.name: Path(np.array(z.area)) for z in world.zones}


def zone_of_point(polys, x, y):
    for name, poly in polys.items():
        if poly.contains_point((x, y)):
            return name
    return ""


def zone_aisles(world, polys):
    """{zone: [(x_west, x_east, y_centre, width)]}: the aisles between consecutive racks of each zone."""
    by_zone = defaultdict(list)
    for r in world.racks:
        by_zone[zone_of_point(polys, r.pose.x, r.pose.y)].append(r)
    out = {}
    for z, racks in by_zone.items():
        racks.sort(key=lambda r: r.pose.y)
        aisles = []
        for a, b in zip(racks, racks[1:]):
            lo, hi = a.pose.y + a.depth / 2, b.pose.y - b.depth / 2
            x0 = max(a.pose.x - a.length / 2, b.pose.x - b.length / 2)
            x1 = min(a.pose.x + a.length / 2, b.pose.x + b.length / 2)
            aisles.append((x0, x1, (lo + hi) / 2, hi - lo))
        out[z] = aisles
    return out


def serpentine(aisles, corridor_y, enter, end_margin=0.5):
    """Waypoints through every aisle (enter=True) or up the west and down the east end corridor."""
    x0, x1 = min(a[0] for a in aisles) - end_margin, max(a[1] for a in aisles) + end_margin
    pts = [(x0, corridor_y)]
    if enter:
        for k, (_, _, yc, _) in enumerate(aisles):
            a, b = (x0, x1) if k % 2 == 0 else (x1, x0)
            pts += [(a, yc), (b, yc)]
        pts.append((pts[-1][0], corridor_y))
    else:
        top = aisles[-1][2]
        pts += [(x0, top), (x1, top), (x1, corridor_y)]
    return pts


def sample_path(pts, step_m):
    """Poses (x, y, yaw) every step_m along the polyline, and its length [m]."""
    poses, length = [], 0.0
    for (ax, ay), (bx, by) in zip(pts, pts[1:]):
        seg = math.hypot(bx - ax, by - ay)
        if seg < 1e-9:
            continue
        yaw = math.atan2(by - ay, bx - ax)
        n = max(1, int(seg / step_m))
        for i in range(n):
            f = i / n
            poses.append((ax + f * (bx - ax), ay + f * (by - ay), yaw))
        length += seg
    poses.append((*pts[-1], poses[-1][2] if poses else 0.0))
    return poses, length


def near_zone(world, zone, margin_m):
    """Items of `zone` and the items of other zones within margin_m of its bounding box."""
    xs, ys = zip(*world.zone(zone).area)
    x0, x1, y0, y1 = min(xs) - margin_m, max(xs) + margin_m, min(ys) - margin_m, max(ys) + margin_m
    return [i for i in world.items if i.zone == zone or (x0 <= i.x <= x1 and y0 <= i.y <= y1)]


def robot_round_rfid(world, zone, pts, seed):
    """Drive the base along `pts` through RfidSimulator; {epc: (t, x, y, yaw, frame, count, best_rssi)}, Δt, d.

    The simulator gets the zone's items and the neighbours' within NEIGHBOUR_M (the rest of the store is
    not simulated, to keep the run to minutes)."""
    from advanrobot_sim.rfid_model import RfidConfig, RfidSimulator
    from advanrobot_sim.rfid_scenarios import antenna_poses, robot_antennas

    ports, mounts = robot_antennas()
    sim = RfidSimulator(dataclasses.replace(world, items=near_zone(world, zone, NEIGHBOUR_M)), ports, RfidConfig(),
                        seed=seed)
    poses, length = sample_path(pts, ROBOT_SPEED_M_S * DT_S)
    seen = {}
    t = 0.0
    for x, y, yaw in poses:
        for r in sim.step(t, DT_S, antenna_poses(mounts, x, y, yaw)):
            if r.epc in seen:
                rec = seen[r.epc]
                rec[5] += 1
                rec[6] = max(rec[6], r.rssi_dbm)
            else:
                seen[r.epc] = [r.stamp_s, x, y, yaw, r.frame, 1, r.rssi_dbm]
        t += DT_S
    return seen, t, length


def robot_round_probability(world, zone, pts, rng):
    """Fallback: items read with P_ROBOT[zone] when the base passes them (nearest pose), neighbours within
    1 m of the zone with probability 0.3."""
    poses, length = sample_path(pts, ROBOT_SPEED_M_S * DT_S)
    xy = np.array([(p[0], p[1]) for p in poses])
    seen = {}
    for it in near_zone(world, zone, 1.0):
        p = P_ROBOT[zone] if it.zone == zone else 0.3
        if rng.random() < p:
            k = int(np.argmin(np.hypot(xy[:, 0] - it.x, xy[:, 1] - it.y)))
            seen[it.epc] = [k * DT_S, *poses[k], "antenna_1_1", 1, -60.0]
    return seen, len(poses) * DT_S, length


def handheld_round(world, zone, aisles, rng, skip_half_aisle):
    """Synthetic handheld round: a person walks every aisle (serpentine) at HANDHELD_SPEED_M_S and reads
    each item with P_HANDHELD[zone] when passing it; returns rows (epc, t), Δt, distance."""
    items = [it for it in world.items if it.zone == zone]
    centres = np.array([a[2] for a in aisles])
    x0, x1 = min(a[0] for a in aisles), max(a[1] for a in aisles)
    aisle_len = x1 - x0
    skipped = int(rng.integers(len(aisles))) if skip_half_aisle else -1
    rows = []
    for it in items:
        k = int(np.argmin(np.abs(centres - it.y)))
        along = (it.x - x0) if k % 2 == 0 else (x1 - it.x)
        if k == skipped and along > aisle_len / 2:
            continue
        if rng.random() < P_HANDHELD[zone]:
            t = (k * (aisle_len + abs(centres[min(k + 1, len(centres) - 1)] - centres[k])) + along) / HANDHELD_SPEED_M_S
            rows.append((it.epc, round(t + rng.uniform(0, 2.0), 2)))
    # a handheld also reads a few items of the neighbouring zones (its reach is short)
    others = [it for it in world.items if it.zone and it.zone != zone]
    for it in rng.choice(others, size=min(15, len(others)), replace=False):
        rows.append((it.epc, round(float(rng.uniform(0, 10)), 2)))
    distance = len(aisles) * aisle_len + abs(centres[-1] - centres[0])
    return rows, distance / HANDHELD_SPEED_M_S, distance


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", choices=("auto", "rfid_model", "probability"), default="auto")
    ap.add_argument("--out", default="out/bench/assessment")
    ap.add_argument("--seed", type=int, default=9)
    ap.add_argument("--zones", nargs="*", default=None, help="only these zones (default: all three)")
    args = ap.parse_args(argv)

    from advanrobot_sim.world import load_world

    model = args.model
    if model == "auto":
        try:
            import advanrobot_sim.rfid_model  # noqa: F401
            model = "rfid_model"
        except ImportError:
            model = "probability"
    os.makedirs(args.out, exist_ok=True)
    data = os.path.join(args.out, "inputs")
    os.makedirs(data, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    t_wall = time.perf_counter()
    world = load_world(WORLD)
    polys = zone_polygons(world)
    aisles = zone_aisles(world, polys)
    zones = args.zones or [z.name for z in world.zones]

    # reference data: ground truth, product types per zone, layout
    write_csv(os.path.join(data, "ground_truth.csv"), ["epc", "zone", "x", "y", "z"],
              [(i.epc, i.zone, i.x, i.y, i.z) for i in world.items])
    sku_zone = sorted({(i.zone, decode_epc(i.epc).sku) for i in world.items if i.zone})
    write_csv(os.path.join(data, "zones.csv"), ["zone", "sku"], sku_zone)
    layout = []
    for z in world.zones:
        xs, ys = zip(*z.area)
        area = 0.5 * abs(sum(xs[i] * ys[i - 1] - xs[i - 1] * ys[i] for i in range(len(xs))))
        for k, (x0, x1, _, width) in enumerate(aisles[z.name]):
            layout.append((z.name, f"{z.name}_aisle{k + 1}", round(area, 2) if k == 0 else "", round(x1 - x0, 3),
                           round(width, 3)))
    write_csv(os.path.join(data, "layout.csv"), ["zone", "aisle", "area_m2", "aisle_length_m", "aisle_width_m"], layout)

    # perpetual inventory: the shelves' counts per SKU, with the usual record errors
    counts = Counter(decode_epc(i.epc).sku for i in world.items if i.zone)
    perpetual = []
    for sku, n in sorted(counts.items()):
        u = rng.random()
        perpetual.append((sku, n + 1 if u < 0.03 else max(0, n - 1) if u < 0.05 else n))
    write_csv(os.path.join(data, "perpetual.csv"), ["sku", "quantity"], perpetual)

    # robot: one task per zone in a task database (schema of docs/ARCHITECTURE.md)
    db = os.path.join(data, "tasks.db")
    if os.path.exists(db):
        os.remove(db)
    con = sqlite3.connect(db)
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("CREATE TABLE tasks (id INTEGER PRIMARY KEY, type TEXT, zones TEXT, start REAL, end REAL, status TEXT, "
                "result TEXT, duration REAL, distance REAL, items INTEGER, bag TEXT)")
    con.execute("CREATE TABLE inventories (task_id INTEGER, epc TEXT, first_seen REAL, x REAL, y REAL, yaw REAL, "
                "antenna TEXT, count INTEGER, best_rssi REAL, zone TEXT)")
    handheld_files, rounds_meta, timing = [], [], {}
    start = 1_800_000_000.0
    for k, zone in enumerate(zones):
        zaisles = aisles[zone]
        enter = min(a[3] for a in zaisles) >= NAV_WIDTH_M
        pts = serpentine(zaisles, -0.6, enter)
        w0 = time.perf_counter()
        if model == "rfid_model":
            seen, dt, dist = robot_round_rfid(world, zone, pts, args.seed + k)
        else:
            seen, dt, dist = robot_round_probability(world, zone, pts, rng)
        timing[zone] = {"robot_sim_s": dt, "robot_wall_s": time.perf_counter() - w0, "aisles_entered": enter}
        print(f"{zone}: robot {'through the aisles' if enter else 'along the end corridors'}: {len(seen)} EPCs, "
              f"{dt:.0f} s simulated, {dist:.0f} m, {timing[zone]['robot_wall_s']:.0f} s wall ({model})", flush=True)
        tid = k + 1
        con.execute("INSERT INTO tasks VALUES (?, 'INVENTORY', ?, ?, ?, 'SUCCEEDED', '', ?, ?, ?, '')",
                    (tid, zone, start, start + dt, dt, dist, len(seen)))
        con.executemany("INSERT INTO inventories VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                        [(tid, e, start + v[0], v[1], v[2], v[3], v[4], v[5], v[6], zone) for e, v in seen.items()])
        start += dt + 60.0
        for h in (1, 2):
            rows, hdt, hdist = handheld_round(world, zone, zaisles, rng, skip_half_aisle=h == 2)
            path = os.path.join(data, f"handheld_{zone}_{h}.csv")
            write_csv(path, ["epc", "timestamp"], rows)
            handheld_files.append(f"{zone}={path}")
            rounds_meta.append(("handheld", f"handheld_{zone}_{h}", zone, round(hdt, 1), round(hdist, 1)))
    con.commit()
    con.close()
    write_csv(os.path.join(data, "rounds.csv"), ["device", "round", "zone", "duration_s", "distance_m"], rounds_meta)

    common = ["assess", "--robot-db", db, "--zones", os.path.join(data, "zones.csv"),
              "--perpetual", os.path.join(data, "perpetual.csv"), "--layout", os.path.join(data, "layout.csv"),
              "--rounds", os.path.join(data, "rounds.csv"), "--ground-truth", os.path.join(data, "ground_truth.csv"),
              "--title", f"store_zones: simulated robot ({model}) vs synthetic handheld"]
    for spec in handheld_files:
        common += ["--handheld", spec]
    # first run: filtered baseline and the alleged misses to search for
    first = os.path.join(args.out, "before_verification")
    assessment_main([*common, "--out", first])
    # the manual search, simulated against the shelves (the ground truth)
    true_by_sku = defaultdict(list)
    for it in world.items:
        true_by_sku[(it.zone, decode_epc(it.epc).sku)].append(it.epc)
    identified = defaultdict(set)
    con = sqlite3.connect(db)
    for (epc,) in con.execute("SELECT epc FROM inventories"):
        identified[decode_epc(epc).sku].add(epc)
    con.close()
    for spec in handheld_files:
        with open(spec.split("=", 1)[1]) as f:
            for row in csv.DictReader(f):
                identified[decode_epc(row["epc"]).sku].add(row["epc"])
    with open(os.path.join(first, "alleged_misses.csv")) as f:
        alleged = list(csv.DictReader(f))
    pending = {}
    for row in alleged:
        key = (row["zone"], row["sku"])
        if key not in pending:
            pending[key] = [e for e in true_by_sku.get(key, []) if e not in identified[row["sku"]]]
        if pending[key]:
            epc = pending[key].pop()
            readable = rng.random() < P_READABLE
            row.update(found="yes", readable="yes" if readable else "no", epc=epc if readable else "")
        else:
            row.update(found="no", readable="no", epc="")
    ver = os.path.join(data, "verification.csv")
    with open(ver, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(alleged[0]) if alleged else ["zone", "sku", "found", "readable", "epc"])
        w.writeheader()
        w.writerows(alleged)
    assessment_main([*common, "--verification", ver, "--out", args.out])
    with open(os.path.join(args.out, "assessment.json")) as f:
        a = json.load(f)
    summary = {"model": model, "world": WORLD, "seed": args.seed, "wall_s": time.perf_counter() - t_wall,
               "timing": timing, "zones": {}}
    for z, za in a["zones"].items():
        summary["zones"][z] = {"sizes": za["sizes"], "alleged_misses": sum(za["alleged_misses"].values()),
                               "verified_misses": len(za["verified_misses"]),
                               "rounds": [{k: r[k] for k in ("device", "name", "size", "duration_s", "distance_m",
                                                             "accuracy", "effective_speed_m_s",
                                                             "effective_read_speed")} for r in za["rounds"]]}
    with open(os.path.join(args.out, "meta.json"), "w") as f:
        json.dump(summary, f, indent=1)
    os.makedirs("out/bench", exist_ok=True)
    with open("out/bench/assessment.json", "w") as f:
        json.dump(summary, f, indent=1)
    print(f"model: {model}; report: {os.path.join(args.out, 'report.html')}; wall {summary['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
