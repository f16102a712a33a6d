"""Costmap of the move_base stand-in: static map + laser obstacle layer, inflated by the robot radius.

Costs follow costmap_2d's convention so that the numbers mean the same as on the real robot:
254 lethal (an obstacle cell), 253 inscribed (closer than the padded robot radius r = robot_radius +
footprint_padding to an obstacle: the robot would touch it), then exp(-cost_scaling_factor * (d - r)) * 252
down to 0 at the inflation radius. The obstacle layer marks laser end points within `obstacle_range` and clears the
cells a beam passed through within `raytrace_range`, like costmap_2d's ObstacleLayer.

No rospy: scans come in as arrays of ranges with the laser pose in the map frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

LETHAL = 254
INSCRIBED = 253
MAX_NON_OBSTACLE = 252


@dataclass(frozen=True)
class CostmapConfig:
    """Parameters with costmap_2d's names and meanings."""

    robot_radius: float = 0.25          # [m] footprint radius (50 cm round base)
    footprint_padding: float = 0.01     # [m] added to the footprint (costmap_2d's default): inscribed radius
    inflation_radius: float = 0.55      # [m] costs fall to 0 beyond this distance from an obstacle
    cost_scaling_factor: float = 5.0    # [1/m] exponential decay of the inflated cost
    obstacle_range: float = 2.5         # [m] laser hits closer than this are marked
    raytrace_range: float = 3.0         # [m] beams clear free space up to this range
    unknown_is_free: bool = True        # plan through unknown cells (navfn's allow_unknown)
    lethal_threshold: int = 65          # map cells >= this (0..100) are obstacles (map_saver's occupied)
    max_beams: int = 360                # scans are thinned to at most this many beams (CPU at high rtf)

    def validate(self):
        if self.footprint_padding < 0:
            raise ValueError(f"parameter 'footprint_padding' must not be negative, got {self.footprint_padding}")
        for name in ("robot_radius", "obstacle_range", "raytrace_range", "cost_scaling_factor"):
            if getattr(self, name) <= 0:
                raise ValueError(f"parameter '{name}' must be positive, got {getattr(self, name)}")
        if self.inflation_radius < self.robot_radius:
            raise ValueError(f"parameter 'inflation_radius' ({self.inflation_radius} m) must be at least "
                             f"robot_radius ({self.robot_radius} m)")
        return self


class Costmap:
    """A 2-D cost grid over the static map's extent (rows = y, cols = x)."""

    def __init__(self, static_grid, resolution, origin_xy, config=None):
        self.config = (config or CostmapConfig()).validate()
        self.resolution = float(resolution)
        self.origin_xy = (float(origin_xy[0]), float(origin_xy[1]))
        static = np.asarray(static_grid)
        self.static_lethal = static >= self.config.lethal_threshold
        self.unknown = static < 0
        if not self.config.unknown_is_free:
            self.static_lethal = np.logical_or(self.static_lethal, self.unknown)
        self.obstacles = np.zeros(static.shape, dtype=bool)
        # laser hits on (or next to) an obstacle the static map already has are not marked again:
        # the hit point on a wall's surface may fall in the free cell before it and would narrow aisles
        self._static_near = ndimage.binary_dilation(self.static_lethal, iterations=1)
        self._cost = None

    @property
    def shape(self):
        return self.static_lethal.shape

    # ---------------------------------------------------------------- coordinates
    def world_to_cell(self, x, y):
        col = np.floor((np.asarray(x, dtype=float) - self.origin_xy[0]) / self.resolution).astype(int)
        row = np.floor((np.asarray(y, dtype=float) - self.origin_xy[1]) / self.resolution).astype(int)
        return row, col

    def cell_to_world(self, row, col):
        return (self.origin_xy[0] + (np.asarray(col) + 0.5) * self.resolution,
                self.origin_xy[1] + (np.asarray(row) + 0.5) * self.resolution)

    def in_bounds(self, row, col):
        row, col = np.asarray(row), np.asarray(col)
        return (row >= 0) & (row < self.shape[0]) & (col >= 0) & (col < self.shape[1])

    # ---------------------------------------------------------------- obstacle layer
    def update_scan(self, laser_x, laser_y, laser_yaw, ranges, angle_min, angle_increment, range_max):
        """Mark laser hits and clear the cells the beams crossed (laser pose in the map frame)."""
        ranges = np.asarray(ranges, dtype=float)
        angles = laser_yaw + angle_min + angle_increment * np.arange(len(ranges))
        stride = max(1, int(math.ceil(len(ranges) / self.config.max_beams)))
        ranges, angles = ranges[::stride], angles[::stride]
        valid = np.isfinite(ranges) & (ranges > 0)
        hit = valid & (ranges < min(range_max, self.config.obstacle_range))
        # clearing: beams that hit nothing (inf or >= range_max) clear up to raytrace_range
        clear_len = np.where(valid & (ranges < range_max), ranges, self.config.raytrace_range)
        clear_len = np.minimum(np.where(np.isfinite(clear_len), clear_len, self.config.raytrace_range),
                               self.config.raytrace_range)
        step = self.resolution * 0.7
        n_steps = int(math.ceil(self.config.raytrace_range / step))
        t = np.arange(n_steps) * step
        # stop half a cell before the hit so the hit cell itself is not cleared
        keep = t[None, :] < (clear_len[:, None] - self.resolution)
        xs = laser_x + np.cos(angles)[:, None] * t[None, :]
        ys = laser_y + np.sin(angles)[:, None] * t[None, :]
        r, c = self.world_to_cell(xs[keep], ys[keep])
        inside = self.in_bounds(r, c)
        self.obstacles[r[inside], c[inside]] = False
        hx = laser_x + np.cos(angles[hit]) * ranges[hit]
        hy = laser_y + np.sin(angles[hit]) * ranges[hit]
        r, c = self.world_to_cell(hx, hy)
        inside = self.in_bounds(r, c)
        r, c = r[inside], c[inside]
        new = ~self._static_near[r, c]
        self.obstacles[r[new], c[new]] = True
        self._cost = None

    def clear_obstacles(self, keep_near_xy=None, reset_distance=0.0):
        """Forget laser marks (clear_costmaps / the conservative reset recovery of move_base).

        With `keep_near_xy`, marks within `reset_distance` [m] of that point are kept.
        """
        if keep_near_xy is None:
            self.obstacles[:] = False
        else:
            rows, cols = np.nonzero(self.obstacles)
            x, y = self.cell_to_world(rows, cols)
            far = np.hypot(x - keep_near_xy[0], y - keep_near_xy[1]) > reset_distance
            self.obstacles[rows[far], cols[far]] = False
        self._cost = None

    # ---------------------------------------------------------------- costs
    def lethal(self):
        return np.logical_or(self.static_lethal, self.obstacles)

    def cost(self):
        """uint8 cost grid (254 lethal, 253 inscribed, decaying to 0 at inflation_radius)."""
        if self._cost is None:
            lethal = self.lethal()
            if lethal.any():
                dist = ndimage.distance_transform_edt(~lethal) * self.resolution
            else:
                dist = np.full(self.shape, np.inf)
            cfg = self.config
            inscribed = cfg.robot_radius + cfg.footprint_padding  # the padded round footprint's radius
            decay = MAX_NON_OBSTACLE * np.exp(-cfg.cost_scaling_factor * (dist - inscribed))
            cost = np.where(dist > cfg.inflation_radius, 0, np.minimum(decay, MAX_NON_OBSTACLE))
            cost = np.where(dist <= inscribed, INSCRIBED, cost)
            cost = np.where(lethal, LETHAL, cost)
            self._cost = cost.astype(np.uint8)
        return self._cost

    def cost_at(self, x, y):
        """Cost of the cell at world (x, y); LETHAL outside the grid."""
        r, c = self.world_to_cell(x, y)
        if not self.in_bounds(r, c):
            return LETHAL
        return int(self.cost()[r, c])

    def static_cost_at(self, x, y):
        """True when (x, y) is an obstacle of the static map (or outside it)."""
        r, c = self.world_to_cell(x, y)
        return (not self.in_bounds(r, c)) or bool(self.static_lethal[r, c])

    def marks_near(self, xs, ys, radius):
        """True when a laser mark lies within `radius` [m] of any of the points (x, y)."""
        if not self.obstacles.any():
            return False
        k = int(math.ceil(radius / self.resolution))
        dr, dc = np.mgrid[-k:k + 1, -k:k + 1]
        disk = (dr * dr + dc * dc) * self.resolution ** 2 <= radius * radius
        dr, dc = dr[disk], dc[disk]
        r, c = self.world_to_cell(np.asarray(xs), np.asarray(ys))
        rr = (r[:, None] + dr[None, :]).ravel()
        cc = (c[:, None] + dc[None, :]).ravel()
        inside = self.in_bounds(rr, cc)
        return bool(self.obstacles[rr[inside], cc[inside]].any())

    def obstacle_points(self):
        """World (x, y) of every cell marked by the laser, as an (n, 2) array."""
        rows, cols = np.nonzero(self.obstacles)
        x, y = self.cell_to_world(rows, cols)
        return np.column_stack([x, y])
