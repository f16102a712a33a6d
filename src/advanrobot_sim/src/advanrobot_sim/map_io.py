"""Occupancy maps in map_server's file format (YAML + PGM), and the world_to_map command line.

The files are the ones map_server reads and map_saver writes (ROS wiki, map_server: "YAML format"):
`image`, `resolution` [m/cell], `origin` [x, y, yaw] of the lower-left pixel, `negate`,
`occupied_thresh`, `free_thresh` and `mode` (only `trinary`, map_server's default, is supported).
In trinary mode a pixel's occupancy probability is p = (255 - v) / 255 (or v / 255 when negated);
p > occupied_thresh is occupied (100), p < free_thresh is free (0), anything between is unknown (-1).
Image row 0 is the top of the map, so rows are flipped against OccupancyGrid's row 0 (lowest y).

No rospy here: a map is an `OccupancyMap` (numpy grid + metadata); conversions to nav_msgs live in
nav_conversions.py.

Usage: `tools/run python -m advanrobot_sim.map_io --world demo_store --out src/advanrobot_sim/maps/demo_store/`
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass
from typing import Tuple

import cv2
import numpy as np
import yaml

FREE = 0
OCCUPIED = 100
UNKNOWN = -1

# map_saver's pixel values and thresholds (map_server/src/map_saver.cpp semantics)
PIXEL_FREE = 254
PIXEL_OCCUPIED = 0
PIXEL_UNKNOWN = 205
SAVER_OCCUPIED_THRESH = 0.65
SAVER_FREE_THRESH = 0.196


class MapError(ValueError):
    """A map file that cannot be used; the message names the file and what is wrong."""

    def __init__(self, message, kind="data"):
        super().__init__(message)
        #: "missing" (no such file), "metadata" (bad YAML) or "data" (bad image): LoadMap result codes
        self.kind = kind


@dataclass
class OccupancyMap:
    """An occupancy grid: `grid` int8 [rows = y, cols = x], 0 free, 100 occupied, -1 unknown.

    `origin` is the pose (x [m], y [m], yaw [rad]) of the lower-left corner of cell (0, 0).
    """

    grid: np.ndarray
    resolution: float
    origin: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = "<memory>"

    @property
    def width(self):
        return int(self.grid.shape[1])

    @property
    def height(self):
        return int(self.grid.shape[0])

    def world_to_cell(self, x, y):
        """(row, col) of the cell containing world point (x, y); the map's yaw is assumed 0."""
        col = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(int)
        return row, col

    def cell_to_world(self, row, col):
        """World (x, y) of the centre of cell (row, col)."""
        return (self.origin[0] + (np.asarray(col) + 0.5) * self.resolution,
                self.origin[1] + (np.asarray(row) + 0.5) * self.resolution)


def _require(meta, key, path, kind):
    if key not in meta:
        raise MapError(f"{path}: key '{key}' is missing (map_server YAML needs image, resolution, origin, "
                       f"occupied_thresh, free_thresh, negate)", kind="metadata")
    value = meta[key]
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise MapError(f"{path}: key '{key}': expected a number, got {value!r}", kind="metadata")
        return float(value)
    if kind is str:
        if not isinstance(value, str) or not value:
            raise MapError(f"{path}: key '{key}': expected a file name, got {value!r}", kind="metadata")
        return value
    raise TypeError(kind)


def load_map(yaml_path):
    """Read a map_server YAML file and its image; raises MapError naming the file and the problem."""
    if not os.path.isfile(yaml_path):
        raise MapError(f"map file '{yaml_path}' does not exist (give the path of a map_server .yaml file)",
                       kind="missing")
    try:
        with open(yaml_path) as f:
            meta = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise MapError(f"{yaml_path}: not a readable YAML file: {e}", kind="metadata") from e
    if not isinstance(meta, dict):
        raise MapError(f"{yaml_path}: expected a YAML mapping with image, resolution, origin, ...", kind="metadata")
    image = _require(meta, "image", yaml_path, str)
    resolution = _require(meta, "resolution", yaml_path, float)
    if resolution <= 0:
        raise MapError(f"{yaml_path}: key 'resolution': expected a positive cell size [m], got {resolution}",
                       kind="metadata")
    origin = meta.get("origin")
    if (not isinstance(origin, list) or len(origin) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in origin)):
        raise MapError(f"{yaml_path}: key 'origin': expected [x, y, yaw] (three numbers), got {origin!r}",
                       kind="metadata")
    occupied_thresh = _require(meta, "occupied_thresh", yaml_path, float)
    free_thresh = _require(meta, "free_thresh", yaml_path, float)
    if not 0.0 <= free_thresh <= occupied_thresh <= 1.0:
        raise MapError(f"{yaml_path}: thresholds must satisfy 0 <= free_thresh ({free_thresh}) <= "
                       f"occupied_thresh ({occupied_thresh}) <= 1", kind="metadata")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(f"{yaml_path}: key 'negate': expected 0 or 1, got {negate!r}", kind="metadata")
    mode = meta.get("mode", "trinary")
    if mode != "trinary":
        raise MapError(f"{yaml_path}: key 'mode': only 'trinary' is supported by this stand-in, got {mode!r}",
                       kind="metadata")
    image_path = image if os.path.isabs(image) else os.path.join(os.path.dirname(os.path.abspath(yaml_path)), image)
    if not os.path.isfile(image_path):
        raise MapError(f"{yaml_path}: image file '{image_path}' does not exist", kind="data")
    pixels = cv2.imread(image_path, cv2.IMREAD_UNCHANGED)
    if pixels is None or pixels.size == 0:
        raise MapError(f"{image_path}: not a readable image (PGM or PNG expected)", kind="data")
    if pixels.dtype != np.uint8:
        raise MapError(f"{image_path}: expected 8-bit pixels, got {pixels.dtype}", kind="data")
    if pixels.ndim == 3:  # colour: map_server averages the colour channels (alpha ignored)
        pixels = pixels[:, :, :3].mean(axis=2)
    value = pixels.astype(float) / 255.0
    p = value if negate else 1.0 - value
    grid = np.full(pixels.shape, UNKNOWN, dtype=np.int8)
    grid[p > occupied_thresh] = OCCUPIED
    grid[p < free_thresh] = FREE
    return OccupancyMap(grid=np.flipud(grid).copy(), resolution=resolution,
                        origin=(float(origin[0]), float(origin[1]), float(origin[2])), source=yaml_path)


def save_map(occ_map, basename):
    """Write `<basename>.pgm` and `<basename>.yaml` like map_saver; returns the YAML path."""
    directory = os.path.dirname(os.path.abspath(basename))
    os.makedirs(directory, exist_ok=True)
    grid = np.asarray(occ_map.grid)
    pixels = np.full(grid.shape, PIXEL_UNKNOWN, dtype=np.uint8)
    # map_saver: 0..25 free, >= 65 occupied, the rest unknown
    pixels[(grid >= 0) & (grid <= 25)] = PIXEL_FREE
    pixels[grid >= 65] = PIXEL_OCCUPIED
    pgm_path = basename + ".pgm"
    if not cv2.imwrite(pgm_path, np.flipud(pixels)):
        raise MapError(f"{pgm_path}: could not be written (check the directory exists and is writable)")
    yaml_path = basename + ".yaml"
    meta = {"image": os.path.basename(pgm_path), "resolution": float(occ_map.resolution),
            "origin": [float(v) for v in occ_map.origin], "negate": 0,
            "occupied_thresh": SAVER_OCCUPIED_THRESH, "free_thresh": SAVER_FREE_THRESH, "mode": "trinary"}
    with open(yaml_path, "w") as f:
        yaml.safe_dump(meta, f, default_flow_style=None, sort_keys=False)
    return yaml_path


FRAME_RECORD_SUFFIX = ".sim_frame.yaml"


def frame_record_path(map_yaml_or_basename):
    """Where the simulator keeps a saved map's frame: `<basename>.sim_frame.yaml` beside `<basename>.yaml`."""
    base = map_yaml_or_basename[:-5] if map_yaml_or_basename.endswith(".yaml") else map_yaml_or_basename
    return base + FRAME_RECORD_SUFFIX


def write_frame_record(basename, map_in_world):
    """Record where a map's frame lies in the simulated world (x, y [m], yaw [rad]).

    Real gmapping puts its map frame at the robot's pose when mapping starts, so a saved map's frame is not the
    world's. The simulator's localisation stand-in needs that pose to give amcl's estimate in the map's frame; the
    mapping stand-in knows it exactly, and this file carries it with the map (real nodes never read it; a site
    folder moved with its maps keeps it). Returns the path written.
    """
    path = frame_record_path(basename)
    x, y, yaw = (float(v) for v in map_in_world)
    with open(path, "w") as f:
        f.write("# advanrobot_sim: the pose of this map's frame in the simulated world, recorded by the mapping\n"
                "# stand-in; only the simulator reads it (real map_server ignores this file)\n"
                f"map_frame_in_world: [{x:.6f}, {y:.6f}, {yaw:.6f}]\n")
    return path


def read_frame_record(map_yaml):
    """The recorded (x, y, yaw) of a map's frame in the world, or None when the map has no record (a world plan,
    a map made by the real gmapping). A record that cannot be read raises MapError naming the file."""
    path = frame_record_path(map_yaml)
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            meta = yaml.safe_load(f)
        pose = meta["map_frame_in_world"]
        x, y, yaw = (float(v) for v in pose)
    except (OSError, yaml.YAMLError, KeyError, TypeError, ValueError) as e:
        raise MapError(f"{path}: not a map frame record (want 'map_frame_in_world: [x, y, yaw]'): {e}",
                       kind="metadata") from e
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise MapError(f"{path}: map_frame_in_world must be finite numbers", kind="metadata")
    return (x, y, yaw)


def map_from_world(world, resolution=0.05, margin=0.5, include_obstacles=False):
    """The static map of a World: walls, racks (and, if asked, obstacles) occupied, the floor free.

    Movable obstacles are left out by default: a map_server map shows the building, not the boxes.
    """
    grid, origin_xy = world.occupancy(resolution=resolution, margin=margin, include_obstacles=include_obstacles)
    return OccupancyMap(grid=np.where(grid >= 50, OCCUPIED, FREE).astype(np.int8), resolution=resolution,
                        origin=(float(origin_xy[0]), float(origin_xy[1]), 0.0), source=world.source)


def agreement(occ_map, reference, known_only=True):
    """Share of cells where two maps on the same grid agree on free/occupied (unknown cells skipped)."""
    a, b = np.asarray(occ_map.grid), np.asarray(reference.grid)
    if a.shape != b.shape:
        raise ValueError(f"maps differ in size: {a.shape} vs {b.shape}")
    mask = (a >= 0) & (b >= 0) if known_only else np.ones(a.shape, dtype=bool)
    if not mask.any():
        return 0.0
    return float(np.mean((a[mask] >= 50) == (b[mask] >= 50)))


def main(argv=None):
    """world_to_map: write map_server files (map.yaml + map.pgm) for a world of advanrobot_sim."""
    from advanrobot_sim.world import WorldError, load_world

    parser = argparse.ArgumentParser(prog="world_to_map", description=main.__doc__)
    parser.add_argument("--world", required=True, help="world name (worlds/<name>.yaml) or path to a world file")
    parser.add_argument("--out", required=True, help="output directory (the files are <out>/<basename>.yaml|pgm)")
    parser.add_argument("--basename", default="map", help="file base name (default: map)")
    parser.add_argument("--resolution", type=float, default=0.05, help="cell size [m] (default 0.05)")
    parser.add_argument("--margin", type=float, default=0.5, help="margin around the floor outline [m]")
    parser.add_argument("--with-obstacles", action="store_true", help="also draw the world's enabled obstacles")
    args = parser.parse_args(argv)
    if args.resolution <= 0:
        parser.error("--resolution must be a positive cell size in metres")
    try:
        world = load_world(args.world)
    except WorldError as e:
        print(f"world_to_map: {e}", file=sys.stderr)
        return 2
    occ = map_from_world(world, args.resolution, args.margin, include_obstacles=args.with_obstacles)
    path = save_map(occ, os.path.join(args.out, args.basename))
    print(f"world_to_map: wrote {path} ({occ.width} x {occ.height} cells of {occ.resolution} m)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
