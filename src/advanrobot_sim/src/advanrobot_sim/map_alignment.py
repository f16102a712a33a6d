"""Where a map's frame lies in the simulator's world: the link between the amcl stand-in's truth and any map.

The amcl stand-in estimates from the simulator's ground truth, which is in the world frame. Real amcl localises
against the map it is given, so its estimate is in that map's frame, whatever its origin: a gmapping map's frame
starts where the odometry started, and zones mapped in separate runs each have their own. `MapAligner` finds the
rigid transform that lays a map's occupied cells on the world's walls and racks (a correlative search around a hint,
coarse then fine, scored by the mean distance to the nearest obstacle, capped), so the stand-in's truth can be given
in the map's frame (`map_truth_node`). The hint is the last accepted pose, or the one an /initialpose implies (the
robot is where the operator or the mission says). A map that does not fit near the hint is refused.

No rospy here: maps are `map_io.OccupancyMap`, poses (x [m], y [m], yaw [rad]).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from advanrobot_sim.se2 import compose, inverse

TIE_BREAK = 0.002   # [m of score per m or rad of offset from the hint]: negligible against a real misfit


@dataclass(frozen=True)
class AlignConfig:
    resolution: float = 0.02     # [m] cell of the world's distance field
    cap_m: float = 0.3           # [m] a cell farther than this from any obstacle counts this much
    accept_m: float = 0.08       # [m] mean distance at or below which the fit is accepted
    search_xy_m: float = 0.4     # [m] coarse search half-width around the hint
    search_yaw: float = 0.2      # [rad]
    coarse_points: int = 200     # occupied cells used by the coarse search
    fine_points: int = 800

    def validate(self):
        for name in ("resolution", "cap_m", "accept_m", "search_xy_m", "search_yaw"):
            if not getattr(self, name) > 0:
                raise ValueError(f"parameter '{name}' must be positive, got {getattr(self, name)}")
        if self.coarse_points < 10 or self.fine_points < self.coarse_points:
            raise ValueError("parameters 'coarse_points' >= 10 and 'fine_points' >= 'coarse_points' are required")
        return self


def occupied_points(occ_map):
    """Centres of the occupied cells of a map, in its frame (OccupancyGrid convention: origin at cell 0's corner)."""
    rows, cols = np.nonzero(np.asarray(occ_map.grid) >= 50)
    x = occ_map.origin[0] + (cols + 0.5) * occ_map.resolution
    y = occ_map.origin[1] + (rows + 0.5) * occ_map.resolution
    c, s = np.cos(occ_map.origin[2]), np.sin(occ_map.origin[2])
    return np.column_stack([occ_map.origin[0] + c * (x - occ_map.origin[0]) - s * (y - occ_map.origin[1]),
                            occ_map.origin[1] + s * (x - occ_map.origin[0]) + c * (y - occ_map.origin[1])])


class MapAligner:
    """Finds the pose of a map's frame in the world (see the module's docstring)."""

    def __init__(self, world, config=None):
        self.config = cfg = (config or AlignConfig()).validate()
        grid, origin = world.occupancy(resolution=cfg.resolution, margin=1.0, include_obstacles=True)
        free = (np.asarray(grid) < 50).astype(np.uint8)
        self._dist = np.minimum(cv2.distanceTransform(free, cv2.DIST_L2, 5) * cfg.resolution, cfg.cap_m)
        self._origin = (float(origin[0]), float(origin[1]))

    def _scores(self, points, poses):
        """Mean capped distance of `points` (N x 2, map frame) to the world's obstacles for each pose (M x 3)."""
        cfg = self.config
        c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
        wx = poses[:, 0][:, None] + c * points[None, :, 0] - s * points[None, :, 1]
        wy = poses[:, 1][:, None] + s * points[None, :, 0] + c * points[None, :, 1]
        col = np.floor((wx - self._origin[0]) / cfg.resolution).astype(int)
        row = np.floor((wy - self._origin[1]) / cfg.resolution).astype(int)
        inside = (row >= 0) & (row < self._dist.shape[0]) & (col >= 0) & (col < self._dist.shape[1])
        d = np.full(wx.shape, cfg.cap_m)
        d[inside] = self._dist[row[inside], col[inside]]
        return d.mean(axis=1)

    def score(self, occ_map, pose):
        points = occupied_points(occ_map)
        if not len(points):
            return self.config.cap_m
        return float(self._scores(points, np.array([pose], dtype=float))[0])

    def align(self, occ_map, hint):
        """(pose of the map frame in the world, score [m]) searched around `hint`; (None, score) when no pose near
        the hint fits within accept_m (another map, or the hint is wrong by more than the search window)."""
        cfg = self.config
        points = occupied_points(occ_map)
        if len(points) < 10:
            return None, cfg.cap_m
        rng = np.random.default_rng(0)   # the same map gives the same answer
        coarse = points[rng.choice(len(points), min(len(points), cfg.coarse_points), replace=False)]
        fine = points[rng.choice(len(points), min(len(points), cfg.fine_points), replace=False)]
        best = tuple(float(v) for v in hint)
        stages = [(cfg.search_xy_m, 0.05, cfg.search_yaw, 0.02, coarse), (0.05, 0.01, 0.024, 0.004, fine),
                  (0.01, 0.0025, 0.004, 0.001, fine)]
        if self.score(occ_map, best) <= cfg.accept_m / 2:
            stages = stages[1:]   # the hint already fits (a zone of the same mapping run): refine only
        for half_xy, step_xy, half_yaw, step_yaw, pts in stages:
            offsets = np.arange(-half_xy, half_xy + 1e-9, step_xy)
            yaws = np.arange(-half_yaw, half_yaw + 1e-9, step_yaw)
            dx, dy, dyaw = np.meshgrid(offsets, offsets, yaws, indexing="ij")
            poses = np.column_stack([best[0] + dx.ravel(), best[1] + dy.ravel(), best[2] + dyaw.ravel()])
            scores = np.concatenate([self._scores(pts, chunk) for chunk in np.array_split(poses, max(1, len(poses)
                                                                                                  // 400))])
            # ties (a plan's cells inside thick racks fit at several offsets) go to the pose nearest the hint
            scores = scores + TIE_BREAK * (np.abs(poses[:, 0] - hint[0]) + np.abs(poses[:, 1] - hint[1])
                                           + np.abs(poses[:, 2] - hint[2]))
            best = tuple(float(v) for v in poses[int(np.argmin(scores))])
        final = self.score(occ_map, best)
        return (best if final <= cfg.accept_m else None), final


def hint_from_initial_pose(truth_in_world, initial_pose_in_map):
    """The map frame's pose in the world if the robot (truly at `truth_in_world`) is at `initial_pose_in_map`."""
    return compose(truth_in_world, inverse(initial_pose_in_map))
