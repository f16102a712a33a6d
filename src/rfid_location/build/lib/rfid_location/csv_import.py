"""Importer for data laid out like the thesis' public RFID location dataset (Table 6.2), written as a bag.

Inputs (CSV with a header row; column names as below, case-insensitive):
- identifications: timestamp (epoch microseconds), antenna (e.g. reader-02.2), rssi [dBm], phase [degrees],
  frequency (kHz; values above 10^7 are taken as Hz);
- robot poses: timestamp (epoch microseconds), x, y, z [m], qx, qy, qz, qw (map frame);
- fixed transforms: parent, child, x, y, z [m], qx, qy, qz, qw (robot frame -> antenna frames; the antenna
  frame of an identification is its antenna id);
- item locations: id (EPC or book id), x, y, z [m], and optionally block and reference.
The bag gets /rfid/reads, /tf (map -> the robot frame), /tf_static and /amcl_pose; the ground truth a CSV.
"""
from __future__ import annotations

import csv

import numpy as np

from .bag import BagWriter
from .data import GroundTruth, LocationError, save_ground_truth


def _rows(path, need):
    try:
        with open(path, newline="") as f:
            rows = [{k.strip().lower(): v for k, v in r.items() if k} for r in csv.DictReader(f)]
    except OSError as e:
        raise LocationError(f"cannot read '{path}': {e.strerror}") from e
    if not rows:
        raise LocationError(f"'{path}' has no rows")
    missing = [c for c in need if c not in rows[0]]
    if missing:
        raise LocationError(f"'{path}' lacks the columns {missing}; it has {sorted(rows[0])}; expected {need}")
    return rows


def _epc_of(item_id):
    s = item_id.strip().upper()
    if all(c in "0123456789ABCDEF" for c in s) and len(s) >= 16:
        return s
    return f"{int(s):024X}" if s.isdigit() else s


def import_csv(reads_csv, poses_csv, transforms_csv, items_csv, bag_path, gt_path, robot_frame=None,
               batch_s=0.1):
    """Convert the four CSV files; returns a summary dict."""
    reads = _rows(reads_csv, ["timestamp", "antenna", "rssi", "phase", "frequency"])
    poses = _rows(poses_csv, ["timestamp", "x", "y", "z", "qx", "qy", "qz", "qw"])
    trs = _rows(transforms_csv, ["parent", "child", "x", "y", "z", "qx", "qy", "qz", "qw"])
    items = _rows(items_csv, ["id", "x", "y", "z"])
    if "epc" not in reads[0] and "id" not in reads[0]:
        raise LocationError(f"'{reads_csv}' needs an 'epc' (or 'id') column naming the item of each read")
    try:
        robot_frame = robot_frame or trs[0]["parent"]
        statics = [(t["parent"], t["child"], [float(t[k]) for k in "xyz"],
                    [float(t[k]) for k in ("qx", "qy", "qz", "qw")]) for t in trs]
        pt = np.array([float(p["timestamp"]) * 1e-6 for p in poses])
        pv = np.array([[float(p[k]) for k in ("x", "y", "z", "qx", "qy", "qz", "qw")] for p in poses])
        rt = np.array([float(r["timestamp"]) * 1e-6 for r in reads])
        freq = np.array([float(r["frequency"]) for r in reads])
        freq_khz = np.where(freq > 1e7, freq / 1e3, freq)
        gt = GroundTruth(np.array([_epc_of(i["id"]) for i in items]),
                         np.array([[float(i[k]) for k in "xyz"] for i in items]),
                         np.array([i.get("block", "") or "" for i in items]),
                         np.array([str(i.get("reference", "0")).strip() in ("1", "true", "True") for i in items]))
    except ValueError as e:
        raise LocationError(f"a value in the CSV input is not a number ({e}); check the columns") from e
    order = np.argsort(pt)
    with BagWriter(bag_path) as w:
        w.write_static(float(min(pt.min(), rt.min())), statics)
        for k in order:
            w.write_tf(pt[k], [("map", robot_frame, pv[k, :3], pv[k, 3:])])
            w.write_amcl(pt[k], pv[k, :3], pv[k, 3:])
        ro = np.argsort(rt, kind="stable")
        batch, start = [], None
        for k in ro:
            r = reads[k]
            ant = r["antenna"].strip()
            reader, _, port = ant.rpartition(".")
            if start is None:
                start = rt[k]
            if rt[k] - start > batch_s and batch:
                w.write_reads(batch[-1][0], batch)
                batch, start = [], rt[k]
            batch.append((rt[k], _epc_of(r.get("epc") or r["id"]), reader or ant,
                          int(port) if port.isdigit() else 0, ant, float(r["rssi"]),
                          np.deg2rad(float(r["phase"])) % (2 * np.pi), int(round(freq_khz[k]))))
        if batch:
            w.write_reads(batch[-1][0], batch)
    save_ground_truth(gt, gt_path)
    return {"reads": len(reads), "poses": len(poses), "transforms": len(trs), "items": len(items),
            "bag": bag_path, "ground_truth": gt_path}
