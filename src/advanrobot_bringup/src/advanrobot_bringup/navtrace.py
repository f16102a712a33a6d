"""Localisation error of a simulated run: amcl's pose against the simulator's ground truth.

Why: the stand-ins and the real nodes must be compared on what the robot believes against where it is. amcl
reports its pose in the map frame, and the simulator its ground truth in the world frame; the two frames differ
by the robot's pose when mapping started (real gmapping puts the map origin there). So the map frame's pose in
the world is measured once, when the recognition starts and the robot stands still (ground truth composed with
the inverse of tf map->base_footprint), and each amcl pose is moved into the world with it. Plain functions and
one buffer class: no rospy, the caller passes the messages' numbers in.
"""
from __future__ import annotations

import bisect
import csv
import math

from advanrobot_sim.se2 import compose, inverse
from advanrobot_sim.se2 import wrap_angle as wrap

TRACE_FIELDS = ("t", "amcl_x", "amcl_y", "amcl_yaw", "truth_x", "truth_y", "truth_yaw")


def map_in_world(truth, map_base):
    """The map frame's pose in the world, from the robot's ground truth (world) and its pose in the map (tf)
    taken at the same moment."""
    return compose(truth, inverse(map_base))


def yaw_of(qz, qw, qx=0.0, qy=0.0):
    """Yaw of a quaternion."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


class TruthBuffer:
    """The latest ground-truth samples, looked up by the nearest stamp (samples arrive in time order)."""

    def __init__(self, keep=4000):
        if keep < 2:
            raise ValueError("TruthBuffer keep must be at least 2")
        self.keep = keep
        self._t = []
        self._pose = []

    def add(self, t, pose):
        if self._t and t < self._t[-1]:   # the clock went back (a restarted simulator): start over
            self._t, self._pose = [], []
        self._t.append(t)
        self._pose.append(tuple(pose))
        if len(self._t) > self.keep:
            drop = len(self._t) - self.keep
            del self._t[:drop]
            del self._pose[:drop]

    def latest(self):
        return (self._t[-1], self._pose[-1]) if self._t else None

    def nearest(self, t, tolerance_s):
        """The pose whose stamp is nearest to t, or None when none is within tolerance_s."""
        if not self._t:
            return None
        i = bisect.bisect_left(self._t, t)
        best = min((j for j in (i - 1, i) if 0 <= j < len(self._t)), key=lambda j: abs(self._t[j] - t))
        return self._pose[best] if abs(self._t[best] - t) <= tolerance_s else None


def errors(rows, origin):
    """(position error [m], |yaw error| [rad]) of each trace row, the amcl pose moved into the world by
    `origin` (the map frame's pose in the world)."""
    out = []
    for r in rows:
        est = compose(origin, (r["amcl_x"], r["amcl_y"], r["amcl_yaw"]))
        out.append((math.hypot(est[0] - r["truth_x"], est[1] - r["truth_y"]), abs(wrap(est[2] - r["truth_yaw"]))))
    return out


def percentile(values, q):
    """The q-th percentile (0..100) with linear interpolation between order statistics (numpy's default)."""
    if not values:
        return float("nan")
    v = sorted(values)
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def error_stats(rows, origin):
    """Mean and 95th percentile of the position and yaw errors of a trace; n = 0 and NaNs when it is empty."""
    errs = errors(rows, origin)
    pos = [e[0] for e in errs]
    yaw = [e[1] for e in errs]
    return {"n": len(errs),
            "mean_m": sum(pos) / len(pos) if pos else float("nan"),
            "p95_m": percentile(pos, 95),
            "max_m": max(pos) if pos else float("nan"),
            "yaw_mean_rad": sum(yaw) / len(yaw) if yaw else float("nan"),
            "yaw_p95_rad": percentile(yaw, 95)}


def write_trace(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=TRACE_FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: f"{r[k]:.4f}" for k in TRACE_FIELDS})


def read_trace(path):
    with open(path, newline="") as f:
        return [{k: float(r[k]) for k in TRACE_FIELDS} for r in csv.DictReader(f)]
