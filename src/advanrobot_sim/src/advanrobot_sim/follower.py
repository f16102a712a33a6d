"""Local controller of the move_base stand-in: pure pursuit along the global plan.

It plays the part of base_local_planner/DWA for a round differential base: it steers towards a
point `lookahead` metres ahead on the path, turns on the spot when that point is far off the
heading, slows down near obstacles and before the goal, keeps velocity and acceleration limits,
and at the end turns to the goal's heading. Tolerances have the names of the real parameters
(xy_goal_tolerance, yaw_goal_tolerance, latch_xy_goal_tolerance).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advanrobot_sim.se2 import wrap_angle

FOLLOWING = "following"
ROTATING = "rotating_to_goal"
DONE = "done"


@dataclass(frozen=True)
class FollowerConfig:
    max_vel_x: float = 0.3            # [m/s]
    min_vel_x: float = 0.05           # [m/s] slowest forward speed while following (except when stopping)
    max_rot_vel: float = 1.0          # [rad/s]
    min_in_place_vel_theta: float = 0.2  # [rad/s]
    acc_lim_x: float = 0.5            # [m/s^2]
    acc_lim_theta: float = 1.5        # [rad/s^2]
    lookahead: float = 0.5            # [m] pure pursuit look-ahead distance
    rotate_in_place_angle: float = 0.9  # [rad] heading error above which the robot turns on the spot
    xy_goal_tolerance: float = 0.15   # [m]
    yaw_goal_tolerance: float = 0.15  # [rad]
    latch_xy_goal_tolerance: bool = False
    trans_stopped_vel: float = 0.01   # [m/s] below this the robot counts as stopped (base_local_planner)
    rot_stopped_vel: float = 0.01     # [rad/s]
    max_control_dt: float = 0.2       # [s] longest step the ramps assume (a late cycle must not allow a jump)
    slowdown_distance: float = 0.8    # [m] clearance below which the speed is reduced
    stop_distance: float = 0.30       # [m] clearance (base centre to obstacle ahead) at which it stops
    heading_gain: float = 1.5         # [1/s] P gain of the final rotation

    def validate(self):
        positive = ("max_vel_x", "max_rot_vel", "acc_lim_x", "acc_lim_theta", "lookahead", "xy_goal_tolerance",
                    "yaw_goal_tolerance", "heading_gain")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"parameter '{name}' must be positive, got {getattr(self, name)}")
        if not 0 <= self.min_vel_x <= self.max_vel_x:
            raise ValueError(f"parameter 'min_vel_x' must be between 0 and max_vel_x, got {self.min_vel_x}")
        if self.slowdown_distance < self.stop_distance:
            raise ValueError("parameter 'slowdown_distance' must be at least stop_distance")
        return self


class PathFollower:
    """Turns (pose, path, clearance) into (v [m/s], w [rad/s]) commands; one instance per goal."""

    def __init__(self, path_xy, goal_yaw, config=None):
        self.config = (config or FollowerConfig()).validate()
        self.path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
        if len(self.path) == 0:
            raise ValueError("empty path")
        self.goal_yaw = float(goal_yaw)
        self.state = FOLLOWING
        self._progress = 0  # index of the path point closest to the robot (never goes back)
        self._v = 0.0
        self._w = 0.0

    def set_path(self, path_xy):
        """A re-plan: keep the state, follow the new path."""
        self.path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
        self._progress = 0

    @property
    def goal_xy(self):
        return self.path[-1]

    def remaining_path(self):
        return self.path[self._progress:]

    def step(self, x, y, yaw, dt, clearance=math.inf, measured_velocity=None):
        """Next (v, w) for the robot at (x, y, yaw) [map frame].

        `clearance` [m]: distance from the base centre to the nearest obstacle ahead.
        `measured_velocity` (v [m/s], w [rad/s]) from odometry: like base_local_planner, the goal is
        reached only once the robot has stopped inside the tolerances, so a pose that lags the robot
        (a loaded machine at a high real-time factor) cannot end the goal while it is still turning.
        Without it, the last command must have been zero.
        """
        cfg = self.config
        dt = min(dt, cfg.max_control_dt)
        dist_goal = math.hypot(self.goal_xy[0] - x, self.goal_xy[1] - y)
        if self.state == FOLLOWING and dist_goal <= cfg.xy_goal_tolerance:
            self.state = ROTATING
        if self.state == ROTATING and not cfg.latch_xy_goal_tolerance and dist_goal > cfg.xy_goal_tolerance:
            self.state = FOLLOWING
        if self.state == DONE:
            return self._limit(0.0, 0.0, dt)
        if self.state == ROTATING:
            err = wrap_angle(self.goal_yaw - yaw)
            if abs(err) <= cfg.yaw_goal_tolerance:
                if self._stopped(measured_velocity):
                    self.state = DONE
                    self._v = self._w = 0.0
                    return 0.0, 0.0
                return self._limit(0.0, 0.0, dt)
            w = math.copysign(max(cfg.min_in_place_vel_theta, min(cfg.max_rot_vel, cfg.heading_gain * abs(err))), err)
            # never overshoot in one step
            w = math.copysign(min(abs(w), abs(err) / max(dt, 1e-3)), err)
            return self._limit(0.0, w, dt)

        tx, ty = self._lookahead_point(x, y)
        dx, dy = tx - x, ty - y
        c, s = math.cos(yaw), math.sin(yaw)
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        heading_err = math.atan2(ly, lx)
        if abs(heading_err) > cfg.rotate_in_place_angle:
            w = math.copysign(
                max(cfg.min_in_place_vel_theta, min(cfg.max_rot_vel, cfg.heading_gain * abs(heading_err))), heading_err)
            return self._limit(0.0, w, dt)
        l2 = max(lx * lx + ly * ly, 1e-6)
        curvature = 2.0 * ly / l2  # pure pursuit
        v = cfg.max_vel_x
        # slow near obstacles: linear between stop_distance and slowdown_distance
        if clearance < cfg.slowdown_distance:
            v *= max(0.0, (clearance - cfg.stop_distance) / (cfg.slowdown_distance - cfg.stop_distance))
        # be able to stop at the goal: v <= sqrt(2 a d)
        v = min(v, math.sqrt(cfg.acc_lim_x * max(dist_goal - 0.5 * cfg.xy_goal_tolerance, 0.0)))
        if clearance > cfg.stop_distance:
            v = max(v, min(cfg.min_vel_x, cfg.max_vel_x))
        else:
            v = 0.0
        w = curvature * v
        if abs(w) > cfg.max_rot_vel:  # keep the curvature: slow down instead of cutting the corner
            v *= cfg.max_rot_vel / abs(w)
            w = math.copysign(cfg.max_rot_vel, w)
        if v == 0.0:
            w = math.copysign(min(cfg.max_rot_vel, cfg.heading_gain * abs(heading_err)), heading_err)
        return self._limit(v, w, dt)

    def _stopped(self, measured_velocity):
        cfg = self.config
        if measured_velocity is None:
            return self._v == 0.0 and self._w == 0.0
        v, w = measured_velocity
        return abs(v) <= cfg.trans_stopped_vel and abs(w) <= cfg.rot_stopped_vel and self._v == 0.0 and self._w == 0.0

    def _lookahead_point(self, x, y):
        p = self.path
        window = p[self._progress:self._progress + 200]
        d = np.hypot(window[:, 0] - x, window[:, 1] - y)
        self._progress += int(np.argmin(d))
        rest = p[self._progress:]
        dr = np.hypot(rest[:, 0] - x, rest[:, 1] - y)
        beyond = np.nonzero(dr >= self.config.lookahead)[0]
        if len(beyond) == 0:
            return float(p[-1, 0]), float(p[-1, 1])
        k = int(beyond[0])
        return float(rest[k, 0]), float(rest[k, 1])

    def _limit(self, v, w, dt):
        """Acceleration and velocity limits relative to the last command."""
        cfg = self.config
        dv = cfg.acc_lim_x * dt
        dw = cfg.acc_lim_theta * dt
        v = min(max(v, self._v - dv), self._v + dv)
        w = min(max(w, self._w - dw), self._w + dw)
        v = min(max(v, 0.0), cfg.max_vel_x)
        w = min(max(w, -cfg.max_rot_vel), cfg.max_rot_vel)
        self._v, self._w = v, w
        return v, w

    def reset_velocity(self, v=0.0, w=0.0):
        """The base was stopped from outside (e.g. a wait): start the ramps from there."""
        self._v, self._w = v, w
