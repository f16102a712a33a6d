"""A small synthetic inventory run for tests and demos: a few racks, a few hundred tags, a straight robot path.

The read model is deliberately simple (read probability and RSSI fall with distance; only tags in front of an
antenna are read; phase = 4*pi*d/lambda + offset), so results are predictable. The simulator's physical model
(advanrobot_sim) is used by bench/location for the realistic figures; this module never imports it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bag import BagWriter
from .data import GroundTruth, save_ground_truth
from .transforms import quat_from_yaw

SPEED_OF_LIGHT = 299792458.0


@dataclass(frozen=True)
class SyntheticConfig:
    racks: int = 3                 # racks along x, one aisle between two racks
    columns: int = 3               # 0.90 m blocks per rack
    shelf_heights: tuple = (0.3, 0.9, 1.5)
    items_per_block: int = 6
    block_width_m: float = 0.9
    rack_depth_m: float = 0.32
    rack_spacing_m: float = 2.0    # centre to centre [m]
    antenna_heights: tuple = (0.3, 0.9, 1.5, 2.1)
    antenna_offset_m: float = 0.22
    speed_mps: float = 0.25
    dt_s: float = 0.1
    read_range_m: float = 1.6      # reads beyond are impossible
    read_prob: float = 0.35        # per antenna, tag and step at 0 m
    misplaced: int = 3             # items whose SKU belongs to another block
    start_s: float = 1000.0        # stamp of the first message [s]


def world_items(cfg, rng):
    """Ground truth: positions, blocks and SGTIN-96 EPCs with one SKU (item reference) per block."""
    from epcpy.epc_schemes.sgtin import SGTIN, SGTINFilterValue

    epcs, pos, blocks, refs = [], [], [], []
    serial = 1
    sku = 0
    for r in range(cfg.racks):
        y_rack = r * cfg.rack_spacing_m
        for side, sgn in (("front", 1.0), ("back", -1.0)):
            for row, z in enumerate(cfg.shelf_heights, start=1):
                for col in range(1, cfg.columns + 1):
                    sku += 1
                    x0 = (col - 1) * cfg.block_width_m
                    for k in range(cfg.items_per_block):
                        x = x0 + (k + 0.5) * cfg.block_width_m / cfg.items_per_block
                        y = y_rack + sgn * cfg.rack_depth_m / 4
                        uri = f"urn:epc:id:sgtin:0614141.{100000 + sku}.{serial}"
                        epcs.append(SGTIN(uri).hex(binary_coding_scheme=SGTIN.BinaryCodingScheme.SGTIN_96,
                                                   filter_value=SGTINFilterValue.POS_ITEM).upper())
                        pos.append((x, y, z + 0.1))
                        blocks.append(f"rack_{r + 1}:{side}:{row}:{col}")
                        refs.append(k == cfg.items_per_block // 2)
                        serial += 1
    epcs = np.array(epcs)
    # misplaced items: swap the EPC (hence the SKU) of a few items with items of far blocks
    n = len(epcs)
    for i in rng.choice(n // 2, size=cfg.misplaced, replace=False):
        j = n - 1 - i
        if not refs[i] and not refs[j]:
            epcs[i], epcs[j] = epcs[j], epcs[i]
    return GroundTruth(epcs, np.array(pos), np.array(blocks), np.array(refs))


def robot_path(cfg):
    """Stamps [s] and poses (x, y, yaw) driving along each aisle, alternating direction (a boustrophedon)."""
    length = cfg.columns * cfg.block_width_m
    ts, xs, ys, yaws = [], [], [], []
    t = cfg.start_s
    aisles = [-cfg.rack_spacing_m / 2 + i * cfg.rack_spacing_m for i in range(cfg.racks + 1)]
    for a, y in enumerate(aisles):
        x_from, x_to = (-0.6, length + 0.6) if a % 2 == 0 else (length + 0.6, -0.6)
        n = int(abs(x_to - x_from) / (cfg.speed_mps * cfg.dt_s))
        for x in np.linspace(x_from, x_to, n):
            ts.append(t)
            xs.append(x)
            ys.append(y)
            yaws.append(0.0 if a % 2 == 0 else np.pi)
            t += cfg.dt_s
        t += 2.0  # turning into the next aisle: no reads, poses still published below
    return np.array(ts), np.array(xs), np.array(ys), np.array(yaws)


def antenna_frames(cfg):
    """(reader, port, frame, xyz in base_link, yaw) per antenna; left antennas look +y, right ones -y."""
    out = []
    k = 0
    for side, yaw, sgn in (("left", np.pi / 2, 1.0), ("right", -np.pi / 2, -1.0)):
        for h in cfg.antenna_heights:
            reader, port = k // 4 + 1, k % 4 + 1
            out.append((f"reader_{reader}", port, f"antenna_{reader}_{port}", (0.0, sgn * cfg.antenna_offset_m,
                                                                             h - 0.05), yaw, side))
            k += 1
    return out


def write_synthetic_bag(bag_path, gt_path=None, config=None, seed=0, map_to_odom=(0.5, -0.2, 0.1)):
    """Simulate a run and write it; returns (GroundTruth, number of reads). map->odom is a fixed offset."""
    cfg = config or SyntheticConfig()
    rng = np.random.default_rng(seed)
    gt = world_items(cfg, rng)
    if gt_path:
        save_ground_truth(gt, gt_path)
    ts, xs, ys, yaws = robot_path(cfg)
    ants = antenna_frames(cfg)
    mo = np.array(map_to_odom)
    c, s = np.cos(mo[2]), np.sin(mo[2])
    offsets = rng.uniform(0, 2 * np.pi, len(gt.epc))
    n_reads = 0
    with BagWriter(bag_path) as w:
        w.write_static(ts[0], [("base_footprint", "base_link", (0, 0, 0.05), (0, 0, 0, 1))]
                       + [("base_link", f, xyz, quat_from_yaw(yaw)[0]) for _r, _p, f, xyz, yaw, _s in ants])
        t_all = np.arange(ts[0], ts[-1] + 3.0, 0.05)
        for k, t in enumerate(t_all):
            i = min(np.searchsorted(ts, t), len(ts) - 1)
            x, y, yaw = np.interp(t, ts, xs), np.interp(t, ts, ys), yaws[i]
            # odom pose = inverse(map->odom) applied to the map pose
            dx, dy = x - mo[0], y - mo[1]
            ox, oy = c * dx + s * dy, -s * dx + c * dy
            tf = [("odom", "base_footprint", (ox, oy, 0.0), quat_from_yaw(yaw - mo[2])[0])]
            if k % 2 == 0:
                tf.append(("map", "odom", (mo[0], mo[1], 0.0), quat_from_yaw(mo[2])[0]))
            w.write_tf(t, tf)
            if k % 10 == 0:
                w.write_amcl(t, (x, y, 0.0), quat_from_yaw(yaw)[0])
        freq_khz = 866300
        lam = SPEED_OF_LIGHT / (freq_khz * 1e3)
        for t, x, y, yaw in zip(ts, xs, ys, yaws):
            batch = []
            cy, sy = np.cos(yaw), np.sin(yaw)
            for reader, port, frame, xyz, ayaw, _side in ants:
                ax = x + cy * xyz[0] - sy * xyz[1]
                ay = y + sy * xyz[0] + cy * xyz[1]
                az = xyz[2] + 0.05
                rel = gt.position - (ax, ay, az)
                d = np.linalg.norm(rel, axis=1)
                bore = np.array([np.cos(yaw + ayaw), np.sin(yaw + ayaw)])
                front = rel[:, :2] @ bore
                p = cfg.read_prob * np.exp(-(d / (0.55 * cfg.read_range_m)) ** 2)
                hit = (d < cfg.read_range_m) & (front > 0.05) & (rng.random(len(d)) < p)
                for j in np.flatnonzero(hit):
                    rssi = -40.0 - 25.0 * np.log10(max(d[j], 0.1)) + rng.normal(0, 1.5)
                    phase = (4 * np.pi * d[j] / lam + offsets[j]) % (2 * np.pi)
                    batch.append((t, gt.epc[j], reader, port, frame, rssi, phase,
                                  freq_khz))
            if batch:
                w.write_reads(t + cfg.dt_s * 0.5, batch)
                n_reads += len(batch)
    return gt, n_reads
