"""Logic of the amcl stand-in: a pose estimate made from the simulator's ground truth, erring as amcl errs.

The real amcl estimates map→odom with a particle filter and updates it only after the robot moved
`update_min_d` or turned `update_min_a` (or on /initialpose). Here the true pose is known; the estimate
is the truth spoiled in the ways real amcl is wrong (docs/navigation.md, "Localisation error"):
- a slowly varying, correlated error in the robot's frame (along and across its heading, and in yaw):
  an Ornstein-Uhlenbeck process over the distance travelled (`error_correlation_dist`), so it only
  changes when the filter updates, i.e. when the robot moves, as amcl's does;
- occasional jumps (`jump_rate` per metre travelled, mostly along the heading: the ambiguous direction
  of a long aisle) that the filter recovers from over `jump_recovery_dist` metres;
- where the laser sees an obstacle of the map ahead or behind (an aisle's end, a wall), the along-heading
  position is fixed: a small error there (`fixed_along`), no new jump, and a jump fades within a metre;
- while the true pose lies outside the free cells of the map amcl holds (e.g. a map that was changed
  on map_server while amcl keeps the old one), a random-walk drift that grows with the distance
  (`lost_drift`), as a filter left with odometry alone;
- all of the above scaled by `noise_scale` (0: a perfect estimate, for tests that check something else);
  optional white noise on every estimate (`noise_xy`, `noise_yaw`; 0 by default);
- a pose given on /initialpose is believed: the first estimate after it is that pose, and the offset
  fades over `convergence_updates` filter updates (95 %), as a filter re-localises while it moves;
- a localisation jump (fault injection) adds a fixed offset until the next /initialpose. The simulator
  tells its fault's offset as a value (latched); each change of that value is a jump (`set_fault_offset`).
The covariance grows with the remaining error, as a filter's spread does while it converges.
`AmclUpdateRule` decides, for each scan, whether the filter updates and whether a pose is published,
with amcl_node.cpp's rules. No rospy: times [s], motions and poses (x, y, yaw) are passed in.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advanrobot_sim.se2 import compose, inverse, relative, wrap_angle

ROTATION_AS_DISTANCE = 0.3  # [m/rad] a turn decorrelates the error as much as this much travel


@dataclass(frozen=True)
class LocalizationConfig:
    noise_scale: float = 1.0             # multiplies every error model below; 0 = the estimate is the truth
    error_along: float = 0.08            # [m] std of the correlated error along the robot's heading
    error_cross: float = 0.025           # [m] std across the heading (an aisle's racks fix it well)
    error_yaw: float = 0.0175            # [rad] std of the correlated heading error (1 degree)
    error_correlation_dist: float = 2.0  # [m] travel over which the correlated error renews itself
    jump_rate: float = 0.05              # [1/m] expected jumps per metre travelled
    jump_along: float = 0.43             # [m] std of a jump along the heading
    jump_cross: float = 0.05             # [m] std of a jump across the heading
    jump_yaw: float = 0.03               # [rad] std of a jump's heading error
    jump_recovery_dist: float = 3.5      # [m] travel over which a jump fades (to 1/e)
    lost_drift: float = 0.1              # [m per sqrt(m)] random-walk growth off the map amcl holds
    fixed_along: float = 0.02            # [m] along-heading std where the laser sees an obstacle ahead or behind
    feature_range: float = 4.0           # [m] such an obstacle within this range fixes the along-heading error
    noise_xy: float = 0.0                # [m] std of white noise on every estimate's x and y
    noise_yaw: float = 0.0               # [rad]
    convergence_updates: int = 10        # filter updates for a wrong /initialpose to fade (95 %)
    min_std_xy: float = 0.02             # [m] floor of the reported standard deviation
    min_std_yaw: float = 0.02            # [rad]

    def validate(self):
        for name in ("noise_scale", "error_along", "error_cross", "error_yaw", "jump_rate", "jump_along",
                     "jump_cross", "jump_yaw", "lost_drift", "noise_xy", "noise_yaw", "min_std_xy", "min_std_yaw"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"parameter '{name}' must be finite and not negative, got {value}")
        if self.fixed_along < 0:
            raise ValueError(f"parameter 'fixed_along' must not be negative, got {self.fixed_along}")
        for name in ("error_correlation_dist", "jump_recovery_dist", "feature_range"):
            if not getattr(self, name) > 0:
                raise ValueError(f"parameter '{name}' must be positive [m], got {getattr(self, name)}")
        if self.convergence_updates < 1:
            raise ValueError(f"parameter 'convergence_updates' must be at least 1, got {self.convergence_updates}")
        return self


class LocalizationStandin:
    """Pose estimate = truth ∘ (fading /initialpose offset) ∘ (correlated error + jumps + drift) + fault + noise."""

    def __init__(self, config=None, seed=None):
        self.config = (config or LocalizationConfig()).validate()
        self._rng = np.random.default_rng(seed)
        self._offset = (0.0, 0.0, 0.0)  # believed pose seen from the true pose, at the last /initialpose
        self._updates = None            # filter updates since that /initialpose (None: no offset)
        self._jump = (0.0, 0.0, 0.0)    # the fault's offset, in the map frame
        self._fault_offset = (0.0, 0.0, 0.0)  # the simulator's localization_jump offset last told
        self._error = np.zeros(3)        # correlated error (along, across, yaw) in the robot frame
        self._jumps = np.zeros(3)        # fading jumps, same frame
        self._drift = np.zeros(3)        # drift while off the map

    def set_initial_pose(self, believed, truth, now_s=None, clear_jump=True):
        """/initialpose: the filter believes `believed` (map frame) while the robot is at `truth`.

        An operator's pose ends a localisation jump; the start pose (`clear_jump=False`) does not.
        The filter's own error starts afresh (its particles were redrawn round the given pose).
        """
        self._offset = relative(truth, believed)
        self._updates = 0
        self._error[:] = 0.0
        self._jumps[:] = 0.0
        self._drift[:] = 0.0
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

    def update(self, d_trans, d_rot, on_map=True, fixed=False):
        """One filter update after the robot moved d_trans [m] and turned d_rot [rad] since the last one.

        `on_map`: the true pose lies on a free cell of the map amcl holds. `fixed`: an obstacle of that map lies
        ahead or behind within `feature_range` (an aisle's end, a wall): the laser fixes the along-heading
        position, so that error is small (`fixed_along`), no jump starts and a jump fades within a metre.
        """
        cfg = self.config
        s = abs(float(d_trans)) + ROTATION_AS_DISTANCE * abs(float(d_rot))
        if self._updates is not None:
            self._updates += 1
            if math.exp(-3.0 * self._updates / cfg.convergence_updates) < 0.01:
                self._updates, self._offset = None, (0.0, 0.0, 0.0)
        if s <= 0.0:
            return
        rho = math.exp(-s / cfg.error_correlation_dist)
        sigma = np.array([cfg.fixed_along if fixed else cfg.error_along, cfg.error_cross, cfg.error_yaw])
        self._error = rho * self._error + math.sqrt(1.0 - rho * rho) * sigma * self._rng.normal(size=3)
        self._jumps *= math.exp(-s / (min(cfg.jump_recovery_dist, 1.0) if fixed else cfg.jump_recovery_dist))
        jumped = self._rng.random() < 1.0 - math.exp(-cfg.jump_rate * s)
        if jumped and not fixed:
            self._jumps += np.array([cfg.jump_along, cfg.jump_cross, cfg.jump_yaw]) * self._rng.normal(size=3)
        if on_map:
            self._drift *= math.exp(-s / cfg.jump_recovery_dist)
        else:
            self._drift += cfg.lost_drift * math.sqrt(s) * self._rng.normal(size=3) * (1.0, 1.0, 0.5)

    def _fade(self):
        if self._updates is None:
            return 0.0
        return math.exp(-3.0 * self._updates / self.config.convergence_updates)

    def error(self, now_s=None):
        """The current deliberate /initialpose error (dx, dy, dyaw) of the estimate, before the others."""
        f = self._fade()
        return (self._offset[0] * f, self._offset[1] * f, self._offset[2] * f)

    def filter_error(self):
        """The correlated error + jumps + drift (along, across, yaw) in the robot frame, scaled."""
        e = self.config.noise_scale * (self._error + self._jumps + self._drift)
        return (float(e[0]), float(e[1]), float(e[2]))

    def estimate(self, truth, now_s=None):
        """(pose (x, y, yaw), 6x6 covariance as a flat list of 36) of base_footprint in the map frame."""
        cfg = self.config
        err = self.error()
        filt = self.filter_error()
        pose = compose(compose(truth, err), filt)
        pose = (pose[0] + self._jump[0], pose[1] + self._jump[1], wrap_angle(pose[2] + self._jump[2]))
        if cfg.noise_xy > 0 or cfg.noise_yaw > 0:
            n = self._rng.normal(size=3) * (cfg.noise_xy, cfg.noise_xy, cfg.noise_yaw)
            pose = (pose[0] + n[0], pose[1] + n[1], wrap_angle(pose[2] + n[2]))
        scale = cfg.noise_scale
        std_xy = (max(cfg.min_std_xy, cfg.noise_xy, scale * cfg.error_along) + math.hypot(err[0], err[1])
                  + math.hypot(filt[0], filt[1]) * 0.5)
        std_yaw = max(cfg.min_std_yaw, cfg.noise_yaw, scale * cfg.error_yaw) + abs(err[2])
        cov = [0.0] * 36
        cov[0] = cov[7] = std_xy ** 2
        cov[35] = std_yaw ** 2
        return pose, cov

    @staticmethod
    def map_to_odom(map_to_base, odom_to_base):
        """map→odom so that map→odom ∘ odom→base = the estimate (what amcl broadcasts)."""
        return compose(map_to_base, inverse(odom_to_base))


class AmclUpdateRule:
    """When amcl_node.cpp's laserReceived updates the filter, publishes /amcl_pose and re-sends map→odom.

    - The first scan after a (new) map or an /initialpose initialises the filter and publishes
      (`force_publication`).
    - After that, the filter updates when the odometry moved more than `update_min_d` in x or in y
      (each compared on its own, in the odom frame, as amcl does) or turned more than `update_min_a`,
      or when an update is forced (request_nomotion_update, force_update_after_* options).
    - Each update counts towards `resample_interval`; only a resampling update (or the forced first
      publication) publishes /amcl_pose and computes a new map→odom. Every other scan re-sends the
      last map→odom with the scan's stamp + transform_tolerance.
    """

    def __init__(self, update_min_d=0.2, update_min_a=math.pi / 6.0, resample_interval=2):
        if update_min_d < 0 or update_min_a < 0:
            raise ValueError("parameters 'update_min_d' and 'update_min_a' must not be negative")
        if resample_interval < 1:
            raise ValueError(f"parameter 'resample_interval' must be at least 1, got {resample_interval}")
        self.update_min_d, self.update_min_a = float(update_min_d), float(update_min_a)
        self.resample_interval = int(resample_interval)
        self.initialised = False
        self.force_update = False
        self._odom = None
        self._resample_count = 0

    def reinitialise(self):
        """A new map or an /initialpose: the next scan initialises the filter and publishes."""
        self.initialised = False

    def on_scan(self, odom_pose):
        """odom→base at the scan's stamp -> (updated, publish, (d_trans, d_rot) since the last update).

        The initialising scan publishes without counting as a motion update (amcl applies no odometry then),
        so a pose given on /initialpose is published as given.
        """
        if not self.initialised:
            self.initialised = True
            self._odom = tuple(odom_pose)
            self._resample_count = 0
            self.force_update = False
            return False, True, (0.0, 0.0)
        dx = odom_pose[0] - self._odom[0]
        dy = odom_pose[1] - self._odom[1]
        da = wrap_angle(odom_pose[2] - self._odom[2])
        update = (abs(dx) > self.update_min_d or abs(dy) > self.update_min_d or abs(da) > self.update_min_a
                  or self.force_update)
        self.force_update = False
        if not update:
            return False, False, (0.0, 0.0)
        self._odom = tuple(odom_pose)
        self._resample_count += 1
        resampled = self._resample_count % self.resample_interval == 0
        return True, resampled, (math.hypot(dx, dy), da)


def on_free_cell(occ, pose):
    """Whether (x, y) of `pose` lies on a free cell of the occupancy map `occ` (map_io.OccupancyMap)."""
    r, c = occ.world_to_cell(pose[0], pose[1])
    r, c = int(r), int(c)
    return 0 <= r < occ.height and 0 <= c < occ.width and 0 <= int(occ.grid[r][c]) < 50


def obstacle_ahead_or_behind(occ, pose, reach_m):
    """Whether an occupied cell of `occ` lies straight ahead of or behind `pose` within `reach_m` [m]: where the
    laser fixes the along-heading position (an aisle's end, a wall)."""
    t = np.arange(0.3, reach_m, occ.resolution * 0.7)
    grid = np.asarray(occ.grid)
    for direction in (0.0, math.pi):
        xs = pose[0] + np.cos(pose[2] + direction) * t
        ys = pose[1] + np.sin(pose[2] + direction) * t
        r, c = occ.world_to_cell(xs, ys)
        inside = (r >= 0) & (r < occ.height) & (c >= 0) & (c < occ.width)
        if (grid[r[inside], c[inside]] >= 50).any():
            return True
    return False


class OfflineAmcl:
    """The amcl stand-in's map→odom along a trajectory, without ROS: for recordings made offline (bench bags).

    Each call is one scan: the update rule of amcl_node.cpp decides whether the filter updates (the error model
    moves on) and whether map→odom is recomputed; between updates map→odom is held, so the believed pose follows
    the odometry, as amcl's does. Defaults: the field's update_min_d 0.1 m, update_min_a 0.2 rad, resample_interval
    1 (config/nav_standins.yaml).
    """

    def __init__(self, occ, config=None, seed=None, update_min_d=0.1, update_min_a=0.2, resample_interval=1):
        self.occ = occ
        self.loc = LocalizationStandin(config, seed)
        self.rule = AmclUpdateRule(update_min_d, update_min_a, resample_interval)
        self._map_to_odom = None

    def map_to_odom(self, truth, odom):
        """map→odom (x, y, yaw) after a scan with the robot truly at `truth` (map frame) and `odom` (odom frame)."""
        updated, publish, (d_trans, d_rot) = self.rule.on_scan(odom)
        if updated:
            self.loc.update(d_trans, d_rot, on_map=on_free_cell(self.occ, truth),
                            fixed=obstacle_ahead_or_behind(self.occ, truth, self.loc.config.feature_range))
        if publish or self._map_to_odom is None:
            self._map_to_odom = LocalizationStandin.map_to_odom(self.loc.estimate(truth)[0], odom)
        return self._map_to_odom

