"""Logic of the amcl stand-in: a pose estimate made from the simulator's ground truth.

The real amcl estimates map→odom with a particle filter. Here the true pose is known, so the
estimate is the truth, spoiled on purpose in the ways our nodes must cope with:
- optional Gaussian noise on every estimate (`noise_xy` [m], `noise_yaw` [rad]);
- a pose given on /initialpose is believed: the estimate starts there, is held for
  `initial_pose_hold` seconds and then converges to the truth with time constant
  `convergence_time / 3` (so ~95 % of the error is gone after `convergence_time` seconds), like a
  filter that re-localises once the laser has seen enough;
- a localisation jump (fault injection) adds a fixed offset to the estimate until the next
  /initialpose. The simulator tells its fault's offset as a value (latched); each change of that
  value is a jump (`set_fault_offset`).
The covariance grows with the remaining error, as a filter's spread does while it converges.
No rospy: times [s] and poses (x, y, yaw) are passed in.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advanrobot_sim.se2 import compose, inverse, relative, wrap_angle


@dataclass(frozen=True)
class LocalizationConfig:
    noise_xy: float = 0.0            # [m] standard deviation of the noise added to x and y
    noise_yaw: float = 0.0           # [rad] standard deviation of the noise added to yaw
    convergence_time: float = 3.0    # [s] time for a wrong initial pose to converge (95 %)
    initial_pose_hold: float = 1.0   # [s] time a given initial pose is believed before converging
    min_std_xy: float = 0.02         # [m] floor of the reported standard deviation
    min_std_yaw: float = 0.02        # [rad]

    def validate(self):
        for name in ("noise_xy", "noise_yaw", "initial_pose_hold", "min_std_xy", "min_std_yaw"):
            if getattr(self, name) < 0:
                raise ValueError(f"parameter '{name}' must not be negative, got {getattr(self, name)}")
        if self.convergence_time <= 0:
            raise ValueError(f"parameter 'convergence_time' must be positive [s], got {self.convergence_time}")
        return self


class LocalizationStandin:
    """Pose estimate = truth ∘ (offset that fades after /initialpose) + jump offset + noise."""

    def __init__(self, config=None, seed=None):
        self.config = (config or LocalizationConfig()).validate()
        self._rng = np.random.default_rng(seed)
        self._offset = (0.0, 0.0, 0.0)  # believed pose seen from the true pose, at _t0
        self._t0 = None
        self._jump = (0.0, 0.0, 0.0)
        self._fault_offset = (0.0, 0.0, 0.0)  # the simulator's localization_jump offset last told

    def set_initial_pose(self, believed, truth, now_s, clear_jump=True):
        """/initialpose: the filter believes `believed` (map frame) while the robot is at `truth`.

        An operator's pose ends a localisation jump; the start pose (`clear_jump=False`) does not.
        """
        self._offset = relative(truth, believed)
        self._t0 = float(now_s)
        if clear_jump:
            self._jump = (0.0, 0.0, 0.0)

    def add_jump(self, dx, dy, dyaw):
        """A localisation fault: the estimate is shifted by (dx, dy, dyaw) until the next /initialpose."""
        self._jump = (self._jump[0] + dx, self._jump[1] + dy, wrap_angle(self._jump[2] + dyaw))

    def set_fault_offset(self, dx, dy, dyaw):
        """The simulator's current localization_jump offset; returns the jump (dx, dy, dyaw) it made.

        The change since the last value told is the jump: so a jump still lasts until the next
        /initialpose, and the same value told again (a latched topic re-delivered on a new connection)
        changes nothing, while a value that arrives late still arrives.
        """
        last = self._fault_offset
        self._fault_offset = (float(dx), float(dy), float(dyaw))
        jump = (dx - last[0], dy - last[1], wrap_angle(dyaw - last[2]))
        self.add_jump(*jump)
        return jump

    def _fade(self, now_s):
        if self._t0 is None:
            return 0.0
        age = now_s - self._t0 - self.config.initial_pose_hold
        if age <= 0:
            return 1.0
        fade = math.exp(-3.0 * age / self.config.convergence_time)
        if fade < 0.01:
            self._t0 = None
            self._offset = (0.0, 0.0, 0.0)
            return 0.0
        return fade

    def error(self, now_s):
        """The current deliberate error (dx, dy, dyaw) of the estimate, before noise and jump."""
        f = self._fade(now_s)
        return (self._offset[0] * f, self._offset[1] * f, self._offset[2] * f)

    def estimate(self, truth, now_s):
        """(pose (x, y, yaw), 6x6 covariance as a flat list of 36) of base_footprint in the map frame."""
        cfg = self.config
        err = self.error(now_s)
        pose = compose(truth, err)
        pose = (pose[0] + self._jump[0], pose[1] + self._jump[1], wrap_angle(pose[2] + self._jump[2]))
        if cfg.noise_xy > 0 or cfg.noise_yaw > 0:
            n = self._rng.normal(size=3) * (cfg.noise_xy, cfg.noise_xy, cfg.noise_yaw)
            pose = (pose[0] + n[0], pose[1] + n[1], wrap_angle(pose[2] + n[2]))
        std_xy = max(cfg.min_std_xy, cfg.noise_xy) + math.hypot(err[0], err[1])
        std_yaw = max(cfg.min_std_yaw, cfg.noise_yaw) + abs(err[2])
        cov = [0.0] * 36
        cov[0] = cov[7] = std_xy ** 2
        cov[35] = std_yaw ** 2
        return pose, cov

    @staticmethod
    def map_to_odom(map_to_base, odom_to_base):
        """map→odom so that map→odom ∘ odom→base = the estimate (what amcl broadcasts)."""
        return compose(map_to_base, inverse(odom_to_base))
