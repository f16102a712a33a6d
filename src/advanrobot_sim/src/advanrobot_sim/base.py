"""Differential-drive base: velocity and acceleration limits, command timeout, collisions, odometry.

The real base (a Robotnik RB-1 customisation, thesis §4.2.2) is a 50 cm round platform that turns in
place; the simulated one follows /cmd_vel within its limits, stops when commands stop arriving (a
dead-man timeout, as base controllers do), refuses to move into walls, racks or obstacles, and
integrates a wheel odometry whose drift is configurable. No rospy here: times are passed in [s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def normalize_angle(a):
    """Angle wrapped to [-pi, pi) [rad]."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def integrate_pose(x, y, yaw, v, w, dt):
    """Exact arc integration of a unicycle for `dt` [s] at linear `v` [m/s] and angular `w` [rad/s]."""
    if abs(w) < 1e-9:
        return x + v * dt * math.cos(yaw), y + v * dt * math.sin(yaw), yaw
    r = v / w
    yaw2 = yaw + w * dt
    return x + r * (math.sin(yaw2) - math.sin(yaw)), y - r * (math.cos(yaw2) - math.cos(yaw)), normalize_angle(yaw2)


def _approach(current, target, max_delta):
    return current + max(-max_delta, min(max_delta, target - current))


class CollisionChecker:
    """Clearance of a round footprint against obstacle segments (x0, y0, x1, y1) [m]."""

    def __init__(self, segments, radius_m):
        self.radius_m = float(radius_m)
        self.set_segments(segments)

    def set_segments(self, segments):
        segs = np.asarray(segments, dtype=float).reshape(-1, 4)
        self._p = segs[:, :2]
        self._d = segs[:, 2:] - segs[:, :2]
        self._l2 = np.maximum((self._d ** 2).sum(axis=1), 1e-12)

    def clearance(self, x, y):
        """Distance [m] from (x, y) to the nearest segment minus the base radius (negative: overlapping)."""
        if not len(self._p):
            return math.inf
        rel = np.array([x, y]) - self._p
        t = np.clip((rel * self._d).sum(axis=1) / self._l2, 0.0, 1.0)
        dist = np.hypot(rel[:, 0] - t * self._d[:, 0], rel[:, 1] - t * self._d[:, 1])
        return float(dist.min()) - self.radius_m


@dataclass
class BaseStep:
    """What one step of the base did: true pose, applied velocities, whether a collision stopped it."""

    x: float
    y: float
    yaw: float
    linear: float     # applied linear velocity [m/s]
    angular: float    # applied angular velocity [rad/s]
    collided: bool    # the commanded motion would have entered an obstacle and was stopped
    timed_out: bool   # no command for longer than the timeout: the base brakes to a stop


class DiffDriveBase:
    """The true motion of the base, in the world (map) frame.

    `set_command` records the last /cmd_vel and when it came; `step` ramps the velocity towards it
    within the acceleration limits, clamps it to the speed limits, and moves unless the footprint
    would then overlap an obstacle more than it does now (so a base that an obstacle was dropped
    onto can still back out).
    """

    def __init__(self, limits, x, y, yaw, cmd_timeout_s=0.5):
        self.limits = limits
        self.cmd_timeout_s = float(cmd_timeout_s)
        self.x, self.y, self.yaw = float(x), float(y), normalize_angle(float(yaw))
        self.linear = 0.0
        self.angular = 0.0
        self._cmd = (0.0, 0.0)
        self._cmd_t_s = -math.inf
        self.collisions = 0

    def set_command(self, linear, angular, t_s):
        """A velocity command [m/s, rad/s] received at sim time `t_s` [s]."""
        if not (math.isfinite(linear) and math.isfinite(angular)):
            return False
        self._cmd = (float(linear), float(angular))
        self._cmd_t_s = float(t_s)
        return True

    def target(self, t_s):
        """The commanded velocity clamped to the speed limits, zero after the command timeout."""
        if t_s - self._cmd_t_s > self.cmd_timeout_s:
            return 0.0, 0.0, True
        lim = self.limits
        v = max(-lim.max_linear_speed, min(lim.max_linear_speed, self._cmd[0]))
        w = max(-lim.max_angular_speed, min(lim.max_angular_speed, self._cmd[1]))
        return v, w, False

    def step(self, t_s, dt_s, checker=None):
        """Advance the base from `t_s` by `dt_s` [s]; `checker` is a CollisionChecker or None."""
        v_t, w_t, timed_out = self.target(t_s)
        lim = self.limits
        v = _approach(self.linear, v_t, lim.max_linear_accel * dt_s)
        w = _approach(self.angular, w_t, lim.max_angular_accel * dt_s)
        nx, ny, nyaw = integrate_pose(self.x, self.y, self.yaw, v, w, dt_s)
        collided = False
        if checker is not None and v != 0.0:
            now = checker.clearance(self.x, self.y)
            after = checker.clearance(nx, ny)
            if after < 0.0 and after < now:
                # A round base turns in place without sweeping new area: keep the rotation, drop the translation.
                collided = True
                self.collisions += 1
                v = 0.0
                nx, ny = self.x, self.y
        self.x, self.y, self.yaw = nx, ny, nyaw
        self.linear, self.angular = v, w
        return BaseStep(self.x, self.y, self.yaw, v, w, collided, timed_out)

    def teleport(self, x, y, yaw):
        self.x, self.y, self.yaw = float(x), float(y), normalize_angle(float(yaw))
        self.linear = self.angular = 0.0


@dataclass(frozen=True)
class OdometryNoise:
    """Odometry drift, as standard deviations proportional to the motion (like amcl's alpha1-alpha4).

    linear_per_m: std of the travelled distance per metre travelled [m/m];
    angular_per_rad: std of the rotation per radian turned [rad/rad];
    angular_per_m: std of the rotation per metre travelled [rad/m].
    All zero: the odometry is exact (the true motion expressed in the odom frame).
    """

    linear_per_m: float = 0.0
    angular_per_rad: float = 0.0
    angular_per_m: float = 0.0

    def is_zero(self):
        return self.linear_per_m == 0.0 and self.angular_per_rad == 0.0 and self.angular_per_m == 0.0


class Odometry:
    """Wheel odometry in the odom frame, which coincides with the base's pose at start (REP 105)."""

    def __init__(self, noise, rng):
        self.noise = noise
        self.rng = rng
        self.x = self.y = self.yaw = 0.0
        self.linear = self.angular = 0.0

    def step(self, linear, angular, dt_s):
        """Integrate the applied velocities [m/s, rad/s] over `dt_s` [s], with drift."""
        v, w = linear, angular
        if not self.noise.is_zero() and (v != 0.0 or w != 0.0):
            dist, rot = abs(v) * dt_s, abs(w) * dt_s
            # Variance grows linearly with the motion of the step, so drift accumulates like a random walk.
            v += self.rng.normal(0.0, self.noise.linear_per_m * math.sqrt(dist)) / dt_s if dist else 0.0
            w += self.rng.normal(0.0, math.sqrt(self.noise.angular_per_rad ** 2 * rot
                                                + self.noise.angular_per_m ** 2 * dist)) / dt_s
        self.x, self.y, self.yaw = integrate_pose(self.x, self.y, self.yaw, v, w, dt_s)
        self.linear, self.angular = v, w
