"""Logic of the gmapping stand-in: an occupancy grid built from laser scans at known poses.

gmapping estimates the poses with a particle filter; the stand-in is given the true pose, so the
map is what a converged SLAM would build. Cells are counted like gmapping's grid: each scan
counts a visit for every cell a beam crossed or ended in and a hit for the end cell; a visited
cell is occupied when hits / visits > `occ_thresh`, free otherwise, unknown when never visited.
The grid grows when a beam ends outside it (the real node's xmin..xmax are only a start size).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advanrobot_sim.map_io import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from advanrobot_sim.se2 import distance, wrap_angle


@dataclass(frozen=True)
class MapperConfig:
    delta: float = 0.05         # [m] cell size
    xmin: float = -10.0         # [m] initial extent of the grid
    ymin: float = -10.0
    xmax: float = 10.0
    ymax: float = 10.0
    max_urange: float = 0.0      # [m] usable beam range; 0 = the scan's range_max
    occ_thresh: float = 0.25    # hits/visits above which a cell is occupied
    linear_update: float = 0.3   # [m] travel between processed scans
    angular_update: float = 0.25  # [rad] rotation between processed scans
    grow_margin: float = 2.0    # [m] extra room added when the grid grows

    def validate(self):
        if self.delta <= 0:
            raise ValueError(f"parameter 'delta' must be a positive cell size [m], got {self.delta}")
        if self.xmax <= self.xmin or self.ymax <= self.ymin:
            raise ValueError("parameters 'xmin' < 'xmax' and 'ymin' < 'ymax' are required")
        if not 0 < self.occ_thresh < 1:
            raise ValueError(f"parameter 'occ_thresh' must be between 0 and 1, got {self.occ_thresh}")
        for name in ("max_urange", "linear_update", "angular_update", "grow_margin"):
            if getattr(self, name) < 0:
                raise ValueError(f"parameter '{name}' must not be negative, got {getattr(self, name)}")
        return self


class OccupancyMapper:
    def __init__(self, config=None):
        self.config = cfg = (config or MapperConfig()).validate()
        self.origin_xy = (cfg.xmin, cfg.ymin)
        w = int(math.ceil((cfg.xmax - cfg.xmin) / cfg.delta))
        h = int(math.ceil((cfg.ymax - cfg.ymin) / cfg.delta))
        self.visits = np.zeros((h, w), dtype=np.uint32)
        self.hits = np.zeros((h, w), dtype=np.uint32)
        self._last_pose = None
        self.scans_used = 0

    def wants_scan(self, robot_pose):
        """True when the robot moved enough since the last processed scan (gmapping's update rule)."""
        if self._last_pose is None:
            return True
        moved = distance(self._last_pose, robot_pose)
        turned = abs(wrap_angle(robot_pose[2] - self._last_pose[2]))
        return moved >= self.config.linear_update or turned >= self.config.angular_update

    def update(self, robot_pose, laser_pose, ranges, angle_min, angle_increment, range_max):
        """Integrate one scan; laser_pose (x, y, yaw) in the map frame."""
        self._last_pose = tuple(robot_pose)
        self.scans_used += 1
        cfg = self.config
        usable = cfg.max_urange if cfg.max_urange > 0 else range_max
        usable = min(usable, range_max)
        r = np.asarray(ranges, dtype=float)
        ang = laser_pose[2] + angle_min + angle_increment * np.arange(len(r))
        valid = ~np.isnan(r) & (r > 0)
        hit = valid & np.isfinite(r) & (r < range_max) & (r <= usable)
        length = np.where(hit, r, usable)
        length = np.where(valid, length, 0.0)
        ends_x = laser_pose[0] + np.cos(ang) * length
        ends_y = laser_pose[1] + np.sin(ang) * length
        self._grow_to(np.concatenate([ends_x, [laser_pose[0]]]), np.concatenate([ends_y, [laser_pose[1]]]))
        step = cfg.delta * 0.5
        t = np.arange(int(math.ceil(usable / step)) + 1) * step
        inside_beam = t[None, :] < (length[:, None] - 0.5 * cfg.delta)
        xs = laser_pose[0] + np.cos(ang)[:, None] * t[None, :]
        ys = laser_pose[1] + np.sin(ang)[:, None] * t[None, :]
        seen = np.zeros(self.visits.shape, dtype=bool)
        rr, cc = self._cells(xs[inside_beam], ys[inside_beam])
        seen[rr, cc] = True
        hit_mask = np.zeros(self.visits.shape, dtype=bool)
        rr, cc = self._cells(ends_x[hit], ends_y[hit])
        hit_mask[rr, cc] = True
        self.visits += (seen | hit_mask)
        self.hits += hit_mask

    def _cells(self, x, y):
        col = np.floor((x - self.origin_xy[0]) / self.config.delta).astype(int)
        row = np.floor((y - self.origin_xy[1]) / self.config.delta).astype(int)
        ok = (row >= 0) & (row < self.visits.shape[0]) & (col >= 0) & (col < self.visits.shape[1])
        return row[ok], col[ok]

    def _grow_to(self, xs, ys):
        cfg = self.config
        h, w = self.visits.shape
        x0, y0 = self.origin_xy
        x1, y1 = x0 + w * cfg.delta, y0 + h * cfg.delta
        need = (xs.min() < x0, ys.min() < y0, xs.max() >= x1, ys.max() >= y1)
        if not any(need):
            return
        m = cfg.grow_margin
        add_left = int(math.ceil((x0 - xs.min() + m) / cfg.delta)) if need[0] else 0
        add_bottom = int(math.ceil((y0 - ys.min() + m) / cfg.delta)) if need[1] else 0
        add_right = int(math.ceil((xs.max() - x1 + m) / cfg.delta)) if need[2] else 0
        add_top = int(math.ceil((ys.max() - y1 + m) / cfg.delta)) if need[3] else 0
        pad = ((add_bottom, add_top), (add_left, add_right))
        self.visits = np.pad(self.visits, pad)
        self.hits = np.pad(self.hits, pad)
        self.origin_xy = (x0 - add_left * cfg.delta, y0 - add_bottom * cfg.delta)

    def to_map(self):
        grid = np.full(self.visits.shape, UNKNOWN, dtype=np.int8)
        seen = self.visits > 0
        ratio = np.divide(self.hits, self.visits, out=np.zeros(self.visits.shape), where=seen)
        grid[seen] = FREE
        grid[seen & (ratio > self.config.occ_thresh)] = OCCUPIED
        return OccupancyMap(grid=grid, resolution=self.config.delta,
                            origin=(self.origin_xy[0], self.origin_xy[1], 0.0), source="slam_gmapping stand-in")
