"""Planar rigid transforms (x [m], y [m], yaw [rad]) used by the navigation stand-ins.

A pose `a_T_b` is the pose of frame b in frame a; compose(a_T_b, b_T_c) = a_T_c.
"""
from __future__ import annotations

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
