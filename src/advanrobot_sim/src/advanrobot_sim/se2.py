"""Planar rigid transforms (x [m], y [m], yaw [rad]) used by the navigation stand-ins.

A pose `a_T_b` is the pose of frame b in frame a; compose(a_T_b, b_T_c) = a_T_c.
"""
from __future__ import annotations

import bisect
import math


def wrap_angle(a):
    """Angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def compose(a, b):
    """a ∘ b for poses given as (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap_angle(a[2] + b[2]))


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], wrap_angle(-a[2]))


def relative(a, b):
    """a⁻¹ ∘ b: pose b seen from pose a."""
    return compose(inverse(a), b)


def distance(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


class PoseHistory:
    """Recent stamped poses, interpolated at a given time (a scan's stamp) [s]."""

    def __init__(self, span_s=2.0):
        self.span_s = span_s
        self._t = []
        self._poses = []

    def add(self, t, pose):
        if self._t and t < self._t[-1]:  # time went backwards (a restarted simulator): start again
            self._t, self._poses = [], []
        self._t.append(float(t))
        self._poses.append(tuple(pose))
        while self._t and self._t[0] < t - self.span_s:
            self._t.pop(0)
            self._poses.pop(0)

    @property
    def latest_time(self):
        return self._t[-1] if self._t else None

    def at(self, t):
        """Pose at time t, or None when t is outside the kept span."""
        if not self._t or t < self._t[0] or t > self._t[-1]:
            return None
        i = bisect.bisect_left(self._t, t)
        if self._t[i] == t or i == 0:
            return self._poses[i]
        t0, t1 = self._t[i - 1], self._t[i]
        a, b = self._poses[i - 1], self._poses[i]
        f = (t - t0) / (t1 - t0)
        return (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), wrap_angle(a[2] + f * wrap_angle(b[2] - a[2])))
