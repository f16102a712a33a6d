"""Does the laser still agree with a zone's map? A cheap layout-change check for the remapping suggestion.

Thesis §4.3.3: "if a significant layout change is detected in one of the zones, the recognition should be rerun
only at that specific zone"; §4.4.2: Maps information "suggests rerunning the recognition when significant layout
changes are detected". While a zone's waypoints are dispatched, scan endpoints are projected into the zone's map:
an endpoint on a cell the map knows as free, farther than a tolerance from any occupied cell, is something the map
does not have (a new shelf, a moved table). The mean fraction of such endpoints over the zone is the disagreement.
"""
import math
import os

import cv2
import numpy as np
import yaml


class MapFileError(ValueError):
    """A map_server YAML file or its image cannot be read."""


class OccupancyMap:
    """A map_server map: known/occupied cells and the distance of every cell to the nearest occupied one [m]."""

    def __init__(self, occupied, known, resolution_m, origin_xy):
        self.occupied = occupied                # bool (rows, cols), row 0 = lowest y
        self.known = known
        self.resolution = resolution_m
        self.origin = origin_xy
        free_of_obstacles = np.where(occupied, 0, 255).astype(np.uint8)
        self.distance_m = cv2.distanceTransform(free_of_obstacles, cv2.DIST_L2, 5) * resolution_m

    @classmethod
    def from_yaml(cls, path):
        try:
            with open(path) as f:
                meta = yaml.safe_load(f)
            image_path = os.path.join(os.path.dirname(path), meta["image"])
            resolution = float(meta["resolution"])
            origin = [float(v) for v in meta["origin"]]
            occupied_thresh = float(meta.get("occupied_thresh", 0.65))
            free_thresh = float(meta.get("free_thresh", 0.196))
            negate = bool(meta.get("negate", 0))
        except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as err:
            raise MapFileError(f"{path}: cannot read the map_server YAML ({err!r})") from None
        grey = cv2.imread(image_path, cv2.IMREAD_GRAYSCALE)
        if grey is None:
            raise MapFileError(f"{path}: cannot read its image {image_path}")
        p = grey.astype(float) / 255.0 if negate else (255.0 - grey.astype(float)) / 255.0
        p = p[::-1]                              # image row 0 is the top (highest y)
        occupied = p > occupied_thresh
        return cls(occupied, occupied | (p < free_thresh), resolution, (origin[0], origin[1]))

    def cells(self, points_xy):
        """(rows, cols, inside) of map-frame points (N, 2) [m]."""
        cols = np.floor((points_xy[:, 0] - self.origin[0]) / self.resolution).astype(int)
        rows = np.floor((points_xy[:, 1] - self.origin[1]) / self.resolution).astype(int)
        inside = (rows >= 0) & (rows < self.occupied.shape[0]) & (cols >= 0) & (cols < self.occupied.shape[1])
        return rows, cols, inside


def scan_endpoints(laser_pose, angle_min, angle_increment, ranges, range_min, range_max):
    """Map-frame endpoints (N, 2) [m] of the valid returns of a scan taken at laser_pose (x, y, yaw)."""
    r = np.asarray(ranges, dtype=float)
    angles = angle_min + angle_increment * np.arange(r.size)
    valid = np.isfinite(r) & (r >= range_min) & (r < range_max)
    x, y, yaw = laser_pose
    a = yaw + angles[valid]
    return np.column_stack((x + r[valid] * np.cos(a), y + r[valid] * np.sin(a)))


def disagreement(occupancy, points_xy, tolerance_m):
    """(fraction of the endpoints on known cells that lie in free space farther than tolerance_m from any occupied
    cell, number of endpoints on known cells). Endpoints off the map or on unknown cells are not counted."""
    if len(points_xy) == 0:
        return 0.0, 0
    rows, cols, inside = occupancy.cells(points_xy)
    rows, cols = rows[inside], cols[inside]
    known = occupancy.known[rows, cols]
    if not known.any():
        return 0.0, 0
    unexpected = occupancy.distance_m[rows[known], cols[known]] > tolerance_m
    return float(unexpected.mean()), int(known.sum())


class LayoutCheck:
    """Accumulates the disagreement of the scans of one zone (mean over scans with enough usable endpoints)."""

    def __init__(self, occupancy, tolerance_m=0.3, min_points=20):
        self._map = occupancy
        self._tolerance = tolerance_m
        self._min_points = min_points
        self._fractions = []

    def add_scan(self, laser_pose, angle_min, angle_increment, ranges, range_min, range_max):
        if not all(math.isfinite(v) for v in laser_pose):
            return
        points = scan_endpoints(laser_pose, angle_min, angle_increment, ranges, range_min, range_max)
        fraction, used = disagreement(self._map, points, self._tolerance)
        if used >= self._min_points:
            self._fractions.append(fraction)

    @property
    def scans(self):
        return len(self._fractions)

    def mean(self):
        """Mean disagreement over the scans, or None when no scan could be used."""
        return float(np.mean(self._fractions)) if self._fractions else None
