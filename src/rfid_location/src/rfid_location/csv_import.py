"""Importer for data laid out like the thesis' public RFID location dataset (Table 6.2), written as a bag.

Inputs (CSV with a header row; column names as below, case-insensitive):
- identifications: timestamp (epoch microseconds; see `time_unit`), epc (hex, or a decimal book id; the column
  may be named id), antenna (e.g. reader-02.2), rssi [dBm],
  phase [degrees], frequency (kHz; values above 10^7 are taken as Hz);
- robot poses: timestamp (epoch microseconds), x, y, z [m], qx, qy, qz, qw (map frame);
- fixed transforms: parent, child, x, y, z [m], qx, qy, qz, qw (robot frame -> antenna frames; the antenna
  frame of an identification is its antenna id);
- item locations: id (EPC or book id), x, y, z [m], and optionally block and reference.
The bag gets /rfid/reads, /tf (map -> the robot frame), /tf_static and /amcl_pose; the ground truth a CSV.
"""
from __future__ import annotations

import os

import numpy as np

from .bag import BagWriter
from .data import GroundTruth, LocationError, number, read_csv_rows, save_ground_truth

TIME_UNITS = {"us": 1e-6, "ms": 1e-3, "s": 1.0}


def _unit_of(stamps):
    """The unit epoch stamps are in, from their size: 'us', 'ms' or 's' (None: not epoch stamps of 1973-2286)."""
    m = float(np.median(np.abs(stamps))) if len(stamps) else 0.0
    for unit, lo in (("us", 1e14), ("ms", 1e11), ("s", 1e8)):
        if lo <= m < lo * 1e2:
            return unit
    return None


def _seconds(path, rows, unit):
    """Stamps [s] of the 'timestamp' column; refuses stamps that look like another unit than `unit`."""
    raw = np.array([number(path, n, r, "timestamp") for n, r in rows])
    looks = _unit_of(raw)
    if unit == "auto":
        if looks is None:
            raise LocationError(f"{path}: cannot tell the unit of the timestamps (median {np.median(raw):.6g}); "
                                "give --time-unit us, ms or s")
        unit = looks
    elif looks is not None and looks != unit:
        n, r = rows[0]
        raise LocationError(f"{path}:{n}: column 'timestamp': {r['timestamp']} looks like epoch {_UNIT_NAMES[looks]}, "
                            f"not {_UNIT_NAMES[unit]} as --time-unit says; give --time-unit {looks} (or auto)")
    t = raw * TIME_UNITS[unit]
    bad = np.flatnonzero((t < 0) | (t >= 2.0 ** 32))
    if len(bad):
        n, r = rows[bad[0]]
        raise LocationError(f"{path}:{n}: column 'timestamp': {r['timestamp']} is {t[bad[0]]:.6g} s, outside the ROS "
                            "time range (0 to 2^32 s); fix the line or --time-unit")
    return t


def _check_pose_rate(path, rows, t):
    """Robot poses come at most at a few hundred Hz: poses microseconds apart are stamps in a coarser unit."""
    gaps = np.diff(np.unique(t))
    if len(gaps) >= 5 and float(np.median(gaps)) < 1e-4:
        raise LocationError(f"{path}:{rows[0][0]}: column 'timestamp': the poses are {np.median(gaps) * 1e6:.3g} us "
                            "apart (median), far too close for robot poses: the stamps look like seconds or "
                            "milliseconds; give --time-unit s or ms")


def _unit_quaternions(path, rows, q):
    bad = np.flatnonzero(np.abs(np.linalg.norm(q, axis=1) - 1.0) > 1e-3)
    if len(bad):
        raise LocationError(f"{path}:{rows[bad[0]][0]}: columns qx,qy,qz,qw are not a unit quaternion; fix or "
                            "delete the line")


_UNIT_NAMES = {"us": "microseconds", "ms": "milliseconds", "s": "seconds"}


def epc_of(item_id):
    """The EPC of an id: hexadecimal of 16 digits or more as it is (upper case), a number (a book id) as 24 hex
    digits, anything else upper case."""
    s = item_id.strip().upper()
    if all(c in "0123456789ABCDEF" for c in s) and len(s) >= 16:
        return s
    return f"{int(s):024X}" if s.isdecimal() else s


def read_transforms(path):
    """(fixed transforms [(parent, child, xyz, quat xyzw)], the first row's parent: the robot frame) of a CSV
    parent, child, x, y, z [m], qx, qy, qz, qw; refuses a quaternion that is not a unit one."""
    trs = read_csv_rows(path, ["parent", "child", "x", "y", "z", "qx", "qy", "qz", "qw"], "transforms CSV")
    statics = [(t["parent"], t["child"], [number(path, n, t, k) for k in "xyz"],
                [number(path, n, t, k) for k in ("qx", "qy", "qz", "qw")]) for n, t in trs]
    _unit_quaternions(path, trs, np.array([q for _p, _c, _x, q in statics]))
    return statics, trs[0][1]["parent"]


def import_csv(reads_csv, poses_csv, transforms_csv, items_csv, bag_path, gt_path, robot_frame=None,
               batch_s=0.1, time_unit="us"):
    """Convert the four CSV files; returns a summary dict. `time_unit`: of the timestamp columns, 'us' (the
    thesis dataset), 'ms', 's' or 'auto' (from their size); stamps that look like another unit are refused."""
    if time_unit not in (*TIME_UNITS, "auto"):
        raise LocationError(f"time unit '{time_unit}' unknown; use us, ms, s or auto")
    reads = read_csv_rows(reads_csv, ["timestamp", "antenna", "rssi", "phase", "frequency"], "identifications CSV")
    poses = read_csv_rows(poses_csv, ["timestamp", "x", "y", "z", "qx", "qy", "qz", "qw"], "poses CSV")
    items = read_csv_rows(items_csv, ["id", "x", "y", "z"], "items CSV")
    if "epc" not in reads[0][1] and "id" not in reads[0][1]:
        raise LocationError(f"{reads_csv}:1: needs an 'epc' (or 'id') column naming the item of each read")
    statics, first_parent = read_transforms(transforms_csv)
    robot_frame = robot_frame or first_parent
    pt = _seconds(poses_csv, poses, time_unit)
    _check_pose_rate(poses_csv, poses, pt)
    pv = np.array([[number(poses_csv, n, p, k) for k in ("x", "y", "z", "qx", "qy", "qz", "qw")] for n, p in poses])
    rt = _seconds(reads_csv, reads, time_unit)
    freq = np.array([number(reads_csv, n, r, "frequency") for n, r in reads])
    rssi = np.array([number(reads_csv, n, r, "rssi", finite=False) for n, r in reads])
    phase = np.array([number(reads_csv, n, r, "phase", finite=False) for n, r in reads])
    freq_khz = np.where(freq > 1e7, freq / 1e3, freq)
    bad = np.flatnonzero((freq_khz < 0) | (freq_khz >= 2.0 ** 32))
    if len(bad):
        raise LocationError(f"{reads_csv}:{reads[bad[0]][0]}: column 'frequency': {freq[bad[0]]:g} is not a carrier "
                            "frequency in kHz or Hz; fix or delete the line")
    _unit_quaternions(poses_csv, poses, pv[:, 3:])
    usable = np.isfinite(rssi) & np.isfinite(phase)  # a read without a signal value is skipped and counted
    if not usable.any():
        raise LocationError(f"{reads_csv}: every read has a NaN or infinite rssi or phase; nothing to import")
    for n, r in reads:
        if not (r.get("epc") or r.get("id")):
            raise LocationError(f"{reads_csv}:{n}: no epc (or id) on the line; fix or delete it")
    try:
        epcs = [epc_of(r.get("epc") or r["id"]) for _n, r in reads]
        gt = GroundTruth(np.array([epc_of(i["id"]) for _n, i in items]),
                         np.array([[number(items_csv, n, i, k) for k in "xyz"] for n, i in items]),
                         np.array([i.get("block", "") for _n, i in items]),
                         np.array([i.get("reference", "0") in ("1", "true", "True") for _n, i in items]))
    except ValueError as e:
        raise LocationError(f"an item id is neither hexadecimal nor a number ({e}); check the id columns") from e
    if not os.path.isdir(os.path.dirname(os.path.abspath(bag_path))):
        raise LocationError(f"the folder of --bag '{bag_path}' does not exist; create it or give another path")
    if not os.path.isdir(os.path.dirname(os.path.abspath(gt_path))):
        raise LocationError(f"the folder of --ground-truth '{gt_path}' does not exist; create it or give another "
                            "path")
    order = np.argsort(pt)
    with BagWriter(bag_path) as w:
        w.write_static(float(min(pt.min(), rt.min())), statics)
        for k in order:
            w.write_tf(pt[k], [("map", robot_frame, pv[k, :3], pv[k, 3:])])
            w.write_amcl(pt[k], pv[k, :3], pv[k, 3:])
        ro = [k for k in np.argsort(rt, kind="stable") if usable[k]]
        batch, start = [], None
        for k in ro:
            r = reads[k][1]
            ant = r["antenna"]
            reader, _, port = ant.rpartition(".")
            if start is None:
                start = rt[k]
            if rt[k] - start > batch_s and batch:
                w.write_reads(batch[-1][0], batch)
                batch, start = [], rt[k]
            batch.append((rt[k], epcs[k], reader or ant, int(port) if port.isdigit() and int(port) < 256 else 0, ant,
                          rssi[k], np.deg2rad(phase[k]) % (2 * np.pi), int(round(freq_khz[k]))))
        if batch:
            w.write_reads(batch[-1][0], batch)
    save_ground_truth(gt, gt_path)
    return {"reads": int(usable.sum()), "skipped_nan_reads": int((~usable).sum()), "poses": len(poses),
            "transforms": len(statics), "items": len(items), "bag": bag_path, "ground_truth": gt_path}
