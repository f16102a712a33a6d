"""Logic of the gmapping stand-in: an occupancy grid built from laser scans, in gmapping's frames.

gmapping estimates the poses with a particle filter; the stand-in is given the true pose, so the map is what a
converged SLAM would build. Everything our nodes can observe follows slam_gmapping (ros-perception/slam_gmapping
`slam_gmapping.cpp`, openslam_gmapping `scanmatcher.cpp`, `grid/map.h`, `gridslamprocessor.cpp`):

- **frame** (`GmappingFrame`): map→odom is the identity until the first scan is processed; gmapping then starts
  its particles at the laser's odom pose, so the map frame is the odom frame of that moment. Its origin is where
  the odometry started (the base driver's start), which is the robot's pose when mapping starts if the robot has
  not moved since; never the simulator's world frame.
- **scans used**: the first one, then one whenever the laser travelled `linearUpdate` or turned `angularUpdate`
  (summed over the scans received since the last one used), or `temporalUpdate` (>= 0) passed.
- **cells**: each used scan counts a visit in every cell a beam crosses and a hit in its end cell; a visited cell
  is occupied when hits / visits > `occ_thresh`, free otherwise, unknown when never visited. Beams longer than
  `maxRange` (`+inf` included), zero or NaN are dropped; beams longer than `maxUrange` clear up to it, no hit.
  gmapping's cell i is centred on origin + i·delta (it rounds), half a cell off the OccupancyGrid convention.
- **extent** (`GridGeometry`): the first map spans xmin..xmax, ymin..ymax rounded down to 32-cell patches; when a
  scan reaches outside, the grid grows by 10 m beyond the farthest point on that side, rounded out to patches.
- **when**: the map is computed at the first used scan, then at a used scan more than `map_update_interval`
  after the scan of the last update (a robot standing still gets no new map).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from advanrobot_sim.map_io import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from advanrobot_sim.se2 import compose, inverse, wrap_angle

PATCH_CELLS = 32        # openslam_gmapping HierarchicalArray2D: patches of 2^5 cells
ENLARGE_STEP_M = 10.0   # openslam_gmapping ScanMatcher::m_enlargeStep


def _round_half_away(v):
    """C's round(): halves away from zero (gmapping's world2map)."""
    return int(math.floor(abs(v) + 0.5)) * (1 if v >= 0 else -1)


def beam_angles(angle_min, angle_increment, count):
    """Angle of each beam of a LaserScan in its frame [rad]."""
    return angle_min + angle_increment * np.arange(count)


@dataclass(frozen=True)
class MapperConfig:
    """slam_gmapping's parameters that shape the map (names: MapperNode.PARAM_NAMES), with its defaults."""

    delta: float = 0.05           # [m] cell size
    xmin: float = -100.0          # [m] initial extent of the grid
    ymin: float = -100.0
    xmax: float = 100.0
    ymax: float = 100.0
    max_range: float = 0.0        # [m] beams beyond are dropped; 0 = the first scan's range_max - 0.01
    max_urange: float = 0.0       # [m] usable beam range; 0 = max_range
    occ_thresh: float = 0.25      # hits/visits above which a cell is occupied
    linear_update: float = 1.0    # [m] laser travel between used scans
    angular_update: float = 0.5   # [rad] laser rotation between used scans
    temporal_update: float = -1.0  # [s] a scan is used this long after the last one (< 0: never)

    def validate(self):
        if self.delta <= 0:
            raise ValueError(f"parameter 'delta' must be a positive cell size [m], got {self.delta}")
        if self.xmax <= self.xmin or self.ymax <= self.ymin:
            raise ValueError("parameters 'xmin' < 'xmax' and 'ymin' < 'ymax' are required")
        if min(self.xmax - self.xmin, self.ymax - self.ymin) < PATCH_CELLS * self.delta:
            raise ValueError(f"parameters xmin..xmax and ymin..ymax must span at least {PATCH_CELLS} cells "
                             f"({PATCH_CELLS * self.delta:g} m): gmapping's grid is made of {PATCH_CELLS}-cell patches")
        if not 0 < self.occ_thresh < 1:
            raise ValueError(f"parameter 'occ_thresh' must be between 0 and 1, got {self.occ_thresh}")
        for name in ("max_range", "max_urange", "linear_update", "angular_update"):
            if getattr(self, name) < 0:
                raise ValueError(f"parameter '{name}' must not be negative, got {getattr(self, name)}")
        return self


class GridGeometry:
    """Extent of gmapping's grid along one axis: `origin` (centre of cell 0) [m] and `cells`."""

    def __init__(self, lo, hi, delta):
        self.delta = delta
        count = int(math.ceil((hi - lo) / delta)) // PATCH_CELLS * PATCH_CELLS
        centre = (lo + hi) / 2.0
        half = _round_half_away((centre - lo) / delta)
        self.origin = centre - half * delta
        self.cells = count

    def index(self, v):
        """gmapping's world2map: the nearest cell centre."""
        return np.floor((np.asarray(v, dtype=float) - self.origin) / self.delta + 0.5).astype(int)

    def grow(self, lo, hi):
        """Cells to add (before, after) so that lo..hi fit, as ScanMatcher::computeActiveArea + Map::resize."""
        first, last = self.origin, self.origin + (self.cells - 1) * self.delta
        i_lo, i_hi = int(self.index(lo)), int(self.index(hi))
        if 0 <= i_lo < self.cells and 0 <= i_hi < self.cells:
            return 0, 0
        lo = first if lo >= first else lo - ENLARGE_STEP_M
        hi = last if hi <= last else hi + ENLARGE_STEP_M
        p_lo = math.floor(int(self.index(lo)) / PATCH_CELLS)
        p_hi = math.ceil(int(self.index(hi)) / PATCH_CELLS)
        before = -p_lo * PATCH_CELLS
        after = (p_hi - p_lo) * PATCH_CELLS - self.cells - before
        self.origin += p_lo * PATCH_CELLS * self.delta
        self.cells += before + after
        return before, after


class GmappingFrame:
    """Where gmapping's map frame lies: the odom frame at the first used scan (map→odom identity until then).

    Poses (x, y, yaw): `truth` is the base in the simulator's world, `odom` the base in the odom frame.
    """

    def __init__(self):
        self.map_in_world = None   # pose of the map frame in the world, fixed at the first used scan

    @property
    def fixed(self):
        return self.map_in_world is not None

    def fix(self, truth, odom):
        if self.map_in_world is None:
            self.map_in_world = compose(truth, inverse(odom))

    def robot_in_map(self, truth):
        return compose(inverse(self.map_in_world), truth) if self.fixed else None

    def map_to_odom(self, truth, odom):
        """Transform map→odom to publish: identity before the first scan, then the correction."""
        if not self.fixed:
            return (0.0, 0.0, 0.0)
        return compose(self.robot_in_map(truth), inverse(odom))


class OccupancyMapper:
    """The grid, counted like gmapping's, with its rule of which scans are used and when the map is computed."""

    def __init__(self, config=None, map_update_interval=5.0):
        self.config = cfg = (config or MapperConfig()).validate()
        self.map_update_interval = map_update_interval
        self.gx = GridGeometry(cfg.xmin, cfg.xmax, cfg.delta)
        self.gy = GridGeometry(cfg.ymin, cfg.ymax, cfg.delta)
        self.visits = np.zeros((self.gy.cells, self.gx.cells), dtype=np.uint32)
        self.hits = np.zeros((self.gy.cells, self.gx.cells), dtype=np.uint32)
        self.scans_used = 0
        self._last_laser = None          # laser pose of the last scan received
        self._linear = self._angular = 0.0
        self._last_used_t = None
        self._last_map_t = None          # stamp of the scan of the last map update

    @property
    def origin_xy(self):
        return (self.gx.origin, self.gy.origin)

    def wants_scan(self, laser_pose, stamp_s):
        """Accumulates the laser's motion since the last scan and says whether this one is used (gmapping's
        GridSlamProcessor::processScan rule)."""
        if self._last_laser is not None:
            self._linear += math.hypot(laser_pose[0] - self._last_laser[0], laser_pose[1] - self._last_laser[1])
            self._angular += abs(wrap_angle(laser_pose[2] - self._last_laser[2]))
        self._last_laser = tuple(laser_pose)
        cfg = self.config
        return (self.scans_used == 0 or self._linear >= cfg.linear_update or self._angular >= cfg.angular_update
                or (cfg.temporal_update >= 0 and stamp_s - self._last_used_t > cfg.temporal_update))

    def map_due(self, stamp_s):
        """After a used scan: is the map computed now (the first one, or map_update_interval since the last)?"""
        if self._last_map_t is None or stamp_s - self._last_map_t > self.map_update_interval:
            self._last_map_t = stamp_s
            return True
        return False

    def update(self, laser_pose, angles, ranges, stamp_s, range_min, range_max):
        """Integrate one used scan: laser_pose (x, y, yaw) in the map frame, each beam's angle in the laser frame
        [rad] and range [m]."""
        self.scans_used += 1
        self._linear = self._angular = 0.0
        self._last_used_t = stamp_s
        cfg = self.config
        max_range = cfg.max_range if cfg.max_range > 0 else range_max - 0.01
        usable = cfg.max_urange if cfg.max_urange > 0 else max_range
        angles, r = np.asarray(angles, dtype=float), np.asarray(ranges, dtype=float)
        r = np.where(r < range_min, range_max, r)     # slam_gmapping: short readings become range_max
        keep = ~np.isnan(r) & (r != 0.0) & (r <= max_range)
        r, angles = r[keep], angles[keep] + laser_pose[2]
        hit = r < usable
        length = np.minimum(r, usable)
        ends_x = laser_pose[0] + np.cos(angles) * length
        ends_y = laser_pose[1] + np.sin(angles) * length
        self._grow_to(np.append(ends_x, laser_pose[0]), np.append(ends_y, laser_pose[1]))
        if not len(r):
            return
        step = cfg.delta * 0.5
        t = np.arange(int(math.ceil(usable / step)) + 1) * step
        inside_beam = t[None, :] < (length[:, None] - 0.5 * cfg.delta)
        xs = laser_pose[0] + np.cos(angles)[:, None] * t[None, :]
        ys = laser_pose[1] + np.sin(angles)[:, None] * t[None, :]
        seen = np.zeros(self.visits.shape, dtype=bool)
        rr, cc = self._cells(xs[inside_beam], ys[inside_beam])
        seen[rr, cc] = True
        hit_mask = np.zeros(self.visits.shape, dtype=bool)
        rr, cc = self._cells(ends_x[hit], ends_y[hit])
        hit_mask[rr, cc] = True
        self.visits += (seen | hit_mask)
        self.hits += hit_mask

    def _cells(self, x, y):
        col, row = self.gx.index(x), self.gy.index(y)
        ok = (row >= 0) & (row < self.visits.shape[0]) & (col >= 0) & (col < self.visits.shape[1])
        return row[ok], col[ok]

    def _grow_to(self, xs, ys):
        left, right = self.gx.grow(float(xs.min()), float(xs.max()))
        bottom, top = self.gy.grow(float(ys.min()), float(ys.max()))
        if left or right or bottom or top:
            pad = ((bottom, top), (left, right))
            self.visits = np.pad(self.visits, pad)
            self.hits = np.pad(self.hits, pad)

    def to_map(self):
        grid = np.full(self.visits.shape, UNKNOWN, dtype=np.int8)
        seen = self.visits > 0
        ratio = np.divide(self.hits, self.visits, out=np.zeros(self.visits.shape), where=seen)
        grid[seen] = FREE
        grid[seen & (ratio > self.config.occ_thresh)] = OCCUPIED
        return OccupancyMap(grid=grid, resolution=self.config.delta,
                            origin=(self.gx.origin, self.gy.origin, 0.0), source="slam_gmapping stand-in")
