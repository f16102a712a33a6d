"""Logic of the move_base stand-in: plan, follow, re-plan when blocked, give up like move_base.

The real move_base runs a global planner on the global costmap, a local planner on the local
costmap, and recovery behaviours when stuck. This stand-in keeps the parts our nodes rely on:
- a goal inside an obstacle of the map, or off the map, is ABORTED at once;
- a plan is made at `planner_frequency` [Hz] (0: only when needed) and at once when an obstacle
  seen by the laser blocks the path within `blocked_check_distance` ahead;
- when no plan can be found for `planner_patience` seconds, it runs move_base's conservative
  reset (forget laser marks farther than `conservative_reset_dist`) once and, if that does not
  help within another `planner_patience`, ABORTS ("Failed to find a valid plan...");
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
from advanrobot_sim.planner import PlanningError, plan_path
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
    cost_weight: float = 3.0              # how strongly plans avoid inflated cells (navfn's cost_factor role)
    corridor_margin: float = 0.05         # [m] added to the robot radius for the "obstacle ahead" corridor

    def validate(self):
        for name in ("planner_frequency", "oscillation_timeout", "cost_weight", "corridor_margin",
                     "conservative_reset_dist"):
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

    def __init__(self, config=None, costmap_config=None, follower_config=None):
        self.config = (config or MoveBaseConfig()).validate()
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
        self._recovered = False
        self._progress_pose = None
        self._progress_s = now_s
        self._blocked = False

    def start_goal(self, goal_pose, now_s):
        """A new goal (x, y, yaw) in the map frame. Returns a StepResult when it is refused at once."""
        self.goal = tuple(float(v) for v in goal_pose)
        self._reset_goal_state(now_s)
        if self.costmap is not None:
            refusal = self._static_refusal()
            if refusal:
                self.goal = None
                return StepResult((0.0, 0.0), ABORTED, refusal)
        return None

    def _static_refusal(self):
        x, y, _ = self.goal
        r, c = self.costmap.world_to_cell(x, y)
        if not self.costmap.in_bounds(r, c):
            return f"goal ({x:.2f}, {y:.2f}) is off the map: aborting"
        if self.costmap.static_lethal[r, c]:
            return f"goal ({x:.2f}, {y:.2f}) is inside an obstacle of the map: aborting"
        return ""

    def cancel(self):
        self.goal = None
        self.follower = None

    def make_plan(self, start_xy, goal_xy):
        """A plan without executing it (move_base's make_plan service); raises PlanningError."""
        if self.costmap is None:
            raise PlanningError("no map received yet", "off_map")
        return plan_path(self.costmap, start_xy, goal_xy, cost_weight=self.config.cost_weight)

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
                path = self.make_plan(robot_pose[:2], self.goal[:2])
            except PlanningError as e:
                # a failed periodic re-plan keeps the last valid plan, as move_base's controller does
                if self.follower is None or self._blocked:
                    self.follower = None
                    return self._no_plan(e, robot_pose, now_s)
            else:
                self._last_valid_plan_s = now_s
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

    def _no_plan(self, error, robot_pose, now_s):
        cfg = self.config
        if error.reason in ("goal_blocked", "off_map") and self._static_refusal():
            return self._abort(self._static_refusal())
        if now_s - self._last_valid_plan_s > cfg.planner_patience:
            if not self._recovered:
                # move_base's conservative reset recovery, then another planner_patience
                self._recovered = True
                self.costmap.clear_obstacles(keep_near_xy=robot_pose[:2], reset_distance=cfg.conservative_reset_dist)
                self._last_valid_plan_s = now_s
            else:
                return self._abort(f"Failed to find a valid plan. Even after executing recovery behaviors. "
                                   f"({error})")
        return StepResult((0.0, 0.0))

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
