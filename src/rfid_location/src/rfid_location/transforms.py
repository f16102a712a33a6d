"""Rigid transforms over time: a small tf tree with interpolation, vectorised over many stamps.

Poses are (position [m], quaternion x, y, z, w). A dynamic edge is interpolated linearly in translation and by
slerp in rotation between the two samples that bracket a stamp; a stamp outside the samples (beyond
`tolerance_s`) or in a gap longer than `max_gap_s` has no pose, as tf2 would refuse to extrapolate.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation


def compose(p_a, q_a, p_b, q_b):
    """T_a * T_b for arrays of poses (n, 3), (n, 4) (or broadcastable single poses)."""
    r_a = Rotation.from_quat(np.atleast_2d(q_a))
    p = np.atleast_2d(p_a) + r_a.apply(np.atleast_2d(p_b))
    q = (r_a * Rotation.from_quat(np.atleast_2d(q_b))).as_quat()
    return p, q


def yaw_of(q):
    """Yaw [rad] of quaternions (n, 4) x, y, z, w."""
    q = np.atleast_2d(q)
    return np.arctan2(2 * (q[:, 3] * q[:, 2] + q[:, 0] * q[:, 1]), 1 - 2 * (q[:, 1] ** 2 + q[:, 2] ** 2))


def quat_from_yaw(yaw):
    yaw = np.atleast_1d(np.asarray(yaw, dtype=float))
    return np.stack([np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)


@dataclass
class DynamicEdge:
    """Samples of parent -> child at increasing stamps [s]."""

    parent: str
    times: np.ndarray
    positions: np.ndarray
    quats: np.ndarray

    def interpolate(self, stamps, tolerance_s=0.05, max_gap_s=1.0):
        """Poses at `stamps` and a mask of the stamps that have one."""
        stamps = np.asarray(stamps, dtype=float)
        n = len(self.times)
        out_p = np.full((len(stamps), 3), np.nan)
        out_q = np.tile([0.0, 0.0, 0.0, 1.0], (len(stamps), 1))
        if n == 0:
            return out_p, out_q, np.zeros(len(stamps), dtype=bool)
        if n == 1:
            ok = np.abs(stamps - self.times[0]) <= tolerance_s
            out_p[ok] = self.positions[0]
            out_q[ok] = self.quats[0]
            return out_p, out_q, ok
        i = np.clip(np.searchsorted(self.times, stamps, side="right") - 1, 0, n - 2)
        t0, t1 = self.times[i], self.times[i + 1]
        ok = (stamps >= self.times[0] - tolerance_s) & (stamps <= self.times[-1] + tolerance_s)
        inside = (stamps >= t0) & (stamps <= t1)
        at_sample = (np.abs(stamps - t0) <= tolerance_s) | (np.abs(stamps - t1) <= tolerance_s)
        ok &= ~inside | ((t1 - t0) <= max_gap_s) | at_sample  # a pose sampled at the stamp needs no interpolation
        u = np.clip((stamps - t0) / np.maximum(t1 - t0, 1e-12), 0.0, 1.0)
        out_p = self.positions[i] + (self.positions[i + 1] - self.positions[i]) * u[:, None]
        r0 = Rotation.from_quat(self.quats[i])
        rel = r0.inv() * Rotation.from_quat(self.quats[i + 1])
        out_q = (r0 * Rotation.from_rotvec(rel.as_rotvec() * u[:, None])).as_quat()
        out_p[~ok] = np.nan
        return out_p, out_q, ok


@dataclass
class TfTree:
    """Static and dynamic edges child -> parent; lookups compose the chain up to a root frame."""

    static: dict = field(default_factory=dict)   # child -> (parent, position (3,), quat (4,))
    dynamic: dict = field(default_factory=dict)  # child -> DynamicEdge
    tolerance_s: float = 0.05
    max_gap_s: float = 1.0

    def parent_of(self, frame):
        if frame in self.dynamic:
            return self.dynamic[frame].parent
        if frame in self.static:
            return self.static[frame][0]
        return None

    def chain(self, root, frame):
        """Frames from `frame` up to `root` (exclusive of root), or None when they are not connected."""
        out = []
        seen = set()
        f = frame
        while f != root:
            if f is None or f in seen:
                return None
            seen.add(f)
            out.append(f)
            f = self.parent_of(f)
        return out

    def frames(self):
        return set(self.static) | set(self.dynamic) | {v[0] for v in self.static.values()} | {
            e.parent for e in self.dynamic.values()}

    def lookup(self, root, frame, stamps):
        """Pose of `frame` in `root` at `stamps`: positions (n, 3), quats (n, 4), mask of stamps with a pose."""
        stamps = np.asarray(stamps, dtype=float)
        n = len(stamps)
        p = np.zeros((n, 3))
        q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
        ok = np.ones(n, dtype=bool)
        chain = self.chain(root, frame)
        if chain is None:
            return np.full((n, 3), np.nan), q, np.zeros(n, dtype=bool)
        # compose from the leaf upwards: T_root_frame = T_root_c_k ... T_c_1_frame
        for child in chain:
            if child in self.dynamic:
                ep, eq, eok = self.dynamic[child].interpolate(stamps, self.tolerance_s, self.max_gap_s)
                ok &= eok
                ep = np.nan_to_num(ep)
            else:
                _, sp, sq = self.static[child]
                ep, eq = np.tile(sp, (n, 1)), np.tile(sq, (n, 1))
            if n:
                p, q = compose(ep, eq, p, q)
        p[~ok] = np.nan
        return p, q, ok
