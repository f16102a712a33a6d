"""Logic of the move_base stand-in: plan, follow, re-plan when blocked, give up like move_base.

The real move_base runs a global planner on the global costmap, a local planner on the local
costmap, and recovery behaviours when stuck. This stand-in keeps the parts our nodes rely on, with
move_base's own rules (move_base.cpp of ros-planning/navigation noetic-devel):
- plans come from a port of GlobalPlanner (`planner.global_planner_plan`) with its parameters
  (`GlobalPlannerConfig`), so a goal in a lethal or inscribed cell, a goal off the costmap, a robot
  whose neighbour cells are all inscribed, and a path only through inscribed cells give no plan, and the
  gradient path on A* potentials (`use_grid_path: false`) fails where GlobalPlanner's does;
- no goal is refused at once except for an invalid quaternion (the node's business): without a plan
  the robot stays, and after `planner_patience` seconds without a valid plan move_base's default
  recovery behaviours run one after the other, each followed by a new plan attempt (conservative
  reset: laser marks farther than `conservative_reset_dist` forgotten; aggressive reset: farther than
  4 × the circumscribed radius, move_base's `aggressive_reset/reset_distance`); when none helped, or
  with `recovery_behavior_enabled: false`, ABORTED "Failed to find a valid plan. Even after executing
  recovery behaviors.";
- a plan is made at `planner_frequency` [Hz] (0: only when needed) and at once when an obstacle
  seen by the laser blocks the path within `blocked_check_distance` ahead; a failed re-plan keeps the
  last valid plan for `planner_patience`, then stops the robot and recovers as above;
- when the robot moves less than `oscillation_distance` in `oscillation_timeout` seconds
  (0 disables the check, as in move_base), it ABORTS;
- SUCCEEDED when the follower is within xy and yaw tolerance of the goal.
Pre-emption and cancel are the action server's business (nav_nodes.py). No rospy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from advanrobot_sim.costmap import Costmap, CostmapConfig
from advanrobot_sim.follower import DONE, FollowerConfig, PathFollower
from advanrobot_sim.planner import GlobalPlannerConfig, PlanningError, global_planner_plan, plan_path
from advanrobot_sim.se2 import compose, distance

ACTIVE = "active"
SUCCEEDED = "succeeded"
ABORTED = "aborted"


@dataclass(frozen=True)
class MoveBaseConfig:
    planner_frequency: float = 1.0        # [Hz] periodic re-planning; 0 = plan only when needed
    controller_frequency: float = 10.0    # [Hz]
    planner_patience: float = 5.0         # [s]
    oscillation_timeout: float = 0.0      # [s] 0 = never
    oscillation_distance: float = 0.5     # [m]
    conservative_reset_dist: float = 3.0  # [m]
    blocked_check_distance: float = 2.5   # [m] how far ahead laser obstacles on the path trigger a re-plan
    cost_weight: float = 3.0              # how strongly the driven path avoids inflated cells (see make_plan)
    corridor_margin: float = 0.05         # [m] added to the robot radius for the "obstacle ahead" corridor
    recovery_behavior_enabled: bool = True
    max_planning_retries: int = -1        # as move_base: -1 = only planner_patience limits the attempts
    circumscribed_radius: float = 0.46    # [m] move_base's local_costmap/circumscribed_radius (aggressive reset)

    def validate(self):
        for name in ("planner_frequency", "oscillation_timeout", "cost_weight", "corridor_margin",
                     "conservative_reset_dist", "circumscribed_radius"):
            if getattr(self, name) < 0:
                raise ValueError(f"parameter '{name}' must not be negative, got {getattr(self, name)}")
        for name in ("controller_frequency", "planner_patience", "oscillation_distance", "blocked_check_distance"):
            if not getattr(self, name) > 0:
                raise ValueError(f"parameter '{name}' must be positive, got {getattr(self, name)}")
        return self


@dataclass
class StepResult:
    cmd: Tuple[float, float]           # (v [m/s], w [rad/s])
    status: str = ACTIVE
    message: str = ""
    new_plan: Optional[list] = None       # [(x, y), ...] when a new plan was made this step


class MoveBaseCore:
    """One navigation goal at a time, on a costmap fed with /map and /scan."""

    def __init__(self, config=None, costmap_config=None, follower_config=None, planner_config=None):
        self.config = (config or MoveBaseConfig()).validate()
        self.planner_config = (planner_config or GlobalPlannerConfig()).validate()
        self.costmap_config = (costmap_config or CostmapConfig()).validate()
        self.follower_config = (follower_config or FollowerConfig()).validate()
        self.costmap = None
        self.clearance = math.inf   # [m] base centre to the nearest laser hit in the corridor ahead
        self.goal = None
        self.follower = None
        self._blocked = False
        self._reset_goal_state(0.0)

    # ------------------------------------------------------------------ inputs
    def set_map(self, occ_map):
        """A new /map: rebuild the costmap (laser marks are kept when the grid is the same)."""
        if abs(occ_map.origin[2]) > 1e-6:
            raise ValueError(f"map origin yaw {occ_map.origin[2]} rad is not supported (rotate the map image)")
        old = self.costmap
        self.costmap = Costmap(occ_map.grid, occ_map.resolution, occ_map.origin[:2], self.costmap_config)
        if old is not None and old.shape == self.costmap.shape and old.origin_xy == self.costmap.origin_xy:
            self.costmap.obstacles = old.obstacles
        self._blocked = self.follower is not None  # re-plan on the new map

    def on_scan(self, robot_pose, laser_pose, ranges, angle_min, angle_increment, range_max):
        """A laser scan with the robot and laser poses (map frame) at its stamp."""
        ranges = np.asarray(ranges, dtype=float)
        angles = angle_min + angle_increment * np.arange(len(ranges))
        ok = np.isfinite(ranges) & (ranges < range_max) & (ranges > 0)
        # hits in the base frame: the clearance in the corridor the robot sweeps going forward
        rel = _relative_xy(robot_pose, laser_pose)
        hx = rel[0] + np.cos(rel[2] + angles[ok]) * ranges[ok]
        hy = rel[1] + np.sin(rel[2] + angles[ok]) * ranges[ok]
        half = self.costmap_config.robot_radius + self.config.corridor_margin
        ahead = (hx > 0) & (np.abs(hy) < half)
        self.clearance = float(hx[ahead].min()) if ahead.any() else math.inf
        if self.costmap is None:
            return
        self.costmap.update_scan(laser_pose[0], laser_pose[1], laser_pose[2], ranges, angle_min, angle_increment,
                                 range_max)
        if self.follower is not None and self._path_blocked():
            self._blocked = True

    def _path_blocked(self):
        ahead = self.follower.remaining_path()
        if len(ahead) < 2:
            return False
        seg = np.hypot(*np.diff(ahead, axis=0).T)
        within = np.concatenate([[0.0], np.cumsum(seg)]) <= self.config.blocked_check_distance
        pts = ahead[within]
        # the plan kept clear of the static map; only laser marks can block it
        return self.costmap.marks_near(pts[:, 0], pts[:, 1], self.costmap_config.robot_radius)

    def clear_costmaps(self):
        if self.costmap is not None:
            self.costmap.clear_obstacles()

    # ------------------------------------------------------------------ goals
    def _reset_goal_state(self, now_s):
        self.follower = None
        self._last_plan_s = -math.inf
        self._last_valid_plan_s = now_s
        self._recovery_index = 0
        self._retries = 0
        self.goal_plannable = True
        self._progress_pose = None
        self._progress_s = now_s
        self._blocked = False

    def start_goal(self, goal_pose, now_s, plannable=True):
        """A new goal (x, y, yaw) in the map frame; always accepted, as move_base accepts every goal.

        `plannable=False`: the goal could not be transformed to the global frame; move_base then hands
        it to the planner in its own frame, which refuses it at every attempt. Returns None.
        """
        self.goal = tuple(float(v) for v in goal_pose)
        self._reset_goal_state(now_s)
        self.goal_plannable = bool(plannable)
        return None

    def cancel(self):
        self.goal = None
        self.follower = None

    def make_plan(self, start_xy, goal_xy):
        """A plan (move_base's make_plan service too); raises PlanningError when GlobalPlanner has none.

        Whether there is a plan is GlobalPlanner's answer (`global_planner_plan`). The path driven is
        the clearance-keeping `plan_path` between the same points: GlobalPlanner's A* path runs along
        the edge of the inscribed band (its cost + neutral_cost wraps to cheap values next to obstacles),
        which DWA follows and this stand-in's pure-pursuit follower cannot (it cuts corners).
        """
        if self.costmap is None:
            raise PlanningError("no map received yet", "off_map")
        planned = global_planner_plan(self.costmap, start_xy, goal_xy, self.planner_config,
                                      unknown=None if self.costmap_config.unknown_is_free else self.costmap.unknown)
        try:
            return plan_path(self.costmap, start_xy, goal_xy, cost_weight=self.config.cost_weight)
        except PlanningError:
            return planned

    def step(self, robot_pose, now_s, dt, measured_velocity=None):
        """One controller cycle for the robot at robot_pose (x, y, yaw) in the map frame.

        `measured_velocity`: (v, w) of the base from /odom, None when unknown.
        """
        if self.goal is None:
            return StepResult((0.0, 0.0), ABORTED, "no active goal")
        if self.costmap is None:
            if now_s - self._last_valid_plan_s > self.config.planner_patience:
                return self._abort("no map received on /map: cannot plan")
            return StepResult((0.0, 0.0))
        cfg = self.config
        new_plan = None
        periodic = cfg.planner_frequency > 0 and now_s - self._last_plan_s >= 1.0 / cfg.planner_frequency
        if self.follower is None or self._blocked or periodic:
            self._last_plan_s = now_s
            try:
                if not self.goal_plannable:
                    raise PlanningError("The goal pose passed to this planner must be in the global frame "
                                        "(its frame could not be transformed).", "bad_frame")
                path = self.make_plan(robot_pose[:2], self.goal[:2])
            except PlanningError as e:
                # a failed re-plan keeps the last valid plan until planner_patience, as move_base's controller does
                self._retries += 1
                if self.follower is None or self._blocked or self._patience_over(now_s):
                    self.follower = None
                    return self._no_plan(e, robot_pose, now_s)
            else:
                self._last_valid_plan_s = now_s
                self._recovery_index = 0
                self._retries = 0
                self._blocked = False
                new_plan = path
                if self.follower is None:
                    self.follower = PathFollower(path, self.goal[2], self.follower_config)
                else:
                    self.follower.set_path(path)
        if self._oscillating(robot_pose, now_s):
            return self._abort(f"the robot moved less than {cfg.oscillation_distance} m in "
                               f"{cfg.oscillation_timeout} s (oscillation): aborting")
        v, w = self.follower.step(robot_pose[0], robot_pose[1], robot_pose[2], dt, self.clearance, measured_velocity)
        if self.follower.state == DONE:
            self.goal = None
            return StepResult((0.0, 0.0), SUCCEEDED, "goal reached", new_plan)
        return StepResult((v, w), ACTIVE, "", new_plan)

    def _patience_over(self, now_s):
        cfg = self.config
        return (now_s - self._last_valid_plan_s > cfg.planner_patience
                or (cfg.max_planning_retries >= 0 and self._retries > cfg.max_planning_retries))

    def _no_plan(self, error, robot_pose, now_s):
        """No valid plan: wait for planner_patience, then move_base's recovery behaviours, then ABORT."""
        if not self._patience_over(now_s):
            return StepResult((0.0, 0.0))
        resets = (self.config.conservative_reset_dist, 4.0 * self.config.circumscribed_radius)
        if self.config.recovery_behavior_enabled and self._recovery_index < len(resets):
            # conservative_reset, then aggressive_reset; each is followed by another plan attempt
            self.costmap.clear_obstacles(keep_near_xy=robot_pose[:2], reset_distance=resets[self._recovery_index])
            self._recovery_index += 1
            self._retries = 0
            return StepResult((0.0, 0.0))
        return self._abort(f"Failed to find a valid plan. Even after executing recovery behaviors. ({error})")

    def _oscillating(self, robot_pose, now_s):
        cfg = self.config
        if cfg.oscillation_timeout <= 0:
            return False
        if self._progress_pose is None or distance(self._progress_pose, robot_pose) >= cfg.oscillation_distance \
                or (self.follower is not None and self.follower.state != "following"):
            self._progress_pose = tuple(robot_pose)
            self._progress_s = now_s
            return False
        return now_s - self._progress_s > cfg.oscillation_timeout

    def _abort(self, message):
        self.goal = None
        self.follower = None
        return StepResult((0.0, 0.0), ABORTED, message)


def _relative_xy(robot_pose, laser_pose):
    """Laser pose in the robot frame."""
    c, s = math.cos(robot_pose[2]), math.sin(robot_pose[2])
    dx, dy = laser_pose[0] - robot_pose[0], laser_pose[1] - robot_pose[1]
    return (c * dx + s * dy, -s * dx + c * dy, laser_pose[2] - robot_pose[2])


def laser_pose_in_map(robot_pose, base_to_laser):
    return compose(robot_pose, base_to_laser)
