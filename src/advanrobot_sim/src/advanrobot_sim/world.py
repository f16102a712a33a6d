"""World description of the simulator: schema, loader, validation and geometry queries.

A world is one YAML file (schema in ../../docs/world_schema.md). It is the single source of truth
for the simulated site: what the laser sees, where the base collides, which tags exist and where
(the ground truth of every accuracy figure), and where the zones and their QR markers are.

Coordinates are in the world frame, which is also the `map` frame of the site (REP 103: metres,
radians, x forward, y left, z up). No rospy here: the nodes pass a World around.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
import yaml

WORLDS_DIR = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "worlds"))

#: RF attenuation classes an item may belong to; the reader model gives each its losses.
MATERIALS = ("apparel", "books", "liquid", "metal_foil", "plastic", "cardboard")
RACK_SIDES = ("front", "back")
#: keys an item may have (compact form: its columns and defaults)
ITEM_KEYS = ("epc", "x", "y", "z", "material", "block", "zone", "reference")
BLOCK_WIDTH_M = 0.90  # §6.1: a block is a 0.90 m wide section of one shelf height of one rack side


class WorldError(ValueError):
    """An invalid world file: the message names the file, the key and what was expected."""


@dataclass(frozen=True)
class Pose2D:
    x: float
    y: float
    yaw: float = 0.0

    def as_list(self):
        return [self.x, self.y, self.yaw]


@dataclass(frozen=True)
class Wall:
    id: str
    start: Tuple[float, float]
    end: Tuple[float, float]
    thickness: float = 0.10


@dataclass(frozen=True)
class Rack:
    """A shelf rack: a box of `length` along its local x axis and `depth` along local y.

    The front face looks towards local +y, the back face towards local -y. `shelf_heights` are the
    heights of the shelf boards [m]; items stand on them. `faces` lists the faces that hold items.
    """

    id: str
    pose: Pose2D
    length: float
    depth: float
    height: float
    shelf_heights: Tuple[float, ...]
    faces: Tuple[str, ...] = RACK_SIDES

    def corners(self):
        """Footprint corners in the world frame, counter-clockwise."""
        c, s = math.cos(self.pose.yaw), math.sin(self.pose.yaw)
        hl, hd = self.length / 2, self.depth / 2
        pts = [(-hl, -hd), (hl, -hd), (hl, hd), (-hl, hd)]
        return [(self.pose.x + c * px - s * py, self.pose.y + s * px + c * py) for px, py in pts]

    def n_columns(self, block_width=BLOCK_WIDTH_M):
        return max(1, int(round(self.length / block_width)))


@dataclass(frozen=True)
class Block:
    """§6.1: a 0.90 m section of one shelf height (row, 1 = lowest) of one side of a rack."""

    rack: str
    side: str
    row: int
    column: int

    @property
    def id(self):
        return f"{self.rack}:{self.side}:{self.row}:{self.column}"

    @staticmethod
    def parse(text):
        rack, side, row, column = text.rsplit(":", 3)
        return Block(rack, side, int(row), int(column))


@dataclass(frozen=True)
class Item:
    epc: str                 # SGTIN-96 (or other) EPC, upper-case hex
    x: float
    y: float
    z: float
    material: str
    block: str = ""          # Block.id, empty for items not on a rack
    zone: str = ""           # zone the item belongs to, empty if none
    reference: bool = False  # reference tag with known location (training, §6.3)


@dataclass(frozen=True)
class Zone:
    name: str
    qr_payload: str
    start: Pose2D
    end: Pose2D
    area: Tuple[Tuple[float, float], ...] = ()  # polygon of the zone in the world frame; empty: whole world
    marker: Optional[Pose2D] = None  # where the QR code hangs (faces the robot at `start`); default: 1 m ahead


@dataclass(frozen=True)
class Obstacle:
    """An axis-free box obstacle; `movable` ones can be moved or removed at run time."""

    id: str
    pose: Pose2D
    size: Tuple[float, float]
    height: float = 1.0
    movable: bool = False
    enabled: bool = True

    def corners(self):
        c, s = math.cos(self.pose.yaw), math.sin(self.pose.yaw)
        hl, hw = self.size[0] / 2, self.size[1] / 2
        pts = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
        return [(self.pose.x + c * px - s * py, self.pose.y + s * px + c * py) for px, py in pts]


@dataclass
class World:
    name: str
    outline: List[Tuple[float, float]]
    walls: List[Wall] = field(default_factory=list)
    racks: List[Rack] = field(default_factory=list)
    items: List[Item] = field(default_factory=list)
    zones: List[Zone] = field(default_factory=list)
    obstacles: List[Obstacle] = field(default_factory=list)
    description: str = ""
    start_pose: Pose2D = field(default_factory=lambda: Pose2D(0.0, 0.0, 0.0))
    block_width: float = BLOCK_WIDTH_M
    source: str = "<memory>"

    # ----------------------------------------------------------------- queries
    def bounds(self):
        """(xmin, ymin, xmax, ymax) of the floor outline [m]."""
        xs = [p[0] for p in self.outline]
        ys = [p[1] for p in self.outline]
        return min(xs), min(ys), max(xs), max(ys)

    def rack(self, rack_id):
        for r in self.racks:
            if r.id == rack_id:
                return r
        raise KeyError(rack_id)

    def zone(self, name):
        for z in self.zones:
            if z.name == name:
                return z
        raise KeyError(f"unknown zone '{name}'; known: {', '.join(z.name for z in self.zones)}")

    def blocks(self):
        """Every block of every rack face (§6.1), in a stable order."""
        out = []
        for r in self.racks:
            for side in r.faces:
                for row in range(1, len(r.shelf_heights) + 1):
                    for col in range(1, r.n_columns(self.block_width) + 1):
                        out.append(Block(r.id, side, row, col))
        return out

    def item_positions(self):
        """(n, 3) array of item positions [m], in the order of `items`."""
        return np.array([(i.x, i.y, i.z) for i in self.items], dtype=float).reshape(-1, 3)

    def segments(self, include_disabled=False):
        """Obstacle boundaries as an (n, 4) array of segments x0, y0, x1, y1 [m] (laser, collisions)."""
        segs = []
        for w in self.walls:
            segs.extend(_box_segments_from_wall(w))
        for r in self.racks:
            segs.extend(_polygon_segments(r.corners()))
        for o in self.obstacles:
            if o.enabled or include_disabled:
                segs.extend(_polygon_segments(o.corners()))
        segs.extend(_polygon_segments(self.outline))
        return np.array(segs, dtype=float).reshape(-1, 4)

    def occupancy(self, resolution=0.05, margin=0.5, include_obstacles=True):
        """Rasterise the world into an occupancy grid.

        Returns (grid, origin_xy): grid is a uint8 array [rows=y, cols=x] with 100 occupied, 0 free,
        and cells outside the floor outline occupied; origin_xy is the world position of cell (0, 0).
        """
        xmin, ymin, xmax, ymax = self.bounds()
        xmin -= margin
        ymin -= margin
        w = int(math.ceil((xmax + margin - xmin) / resolution))
        h = int(math.ceil((ymax + margin - ymin) / resolution))
        cx = xmin + (np.arange(w) + 0.5) * resolution
        cy = ymin + (np.arange(h) + 0.5) * resolution
        gx, gy = np.meshgrid(cx, cy)
        occ = ~_points_in_polygon(gx, gy, self.outline)
        for wall in self.walls:
            occ |= _points_in_polygon(gx, gy, _wall_polygon(wall))
        for r in self.racks:
            occ |= _points_in_polygon(gx, gy, r.corners())
        if include_obstacles:
            for o in self.obstacles:
                if o.enabled:
                    occ |= _points_in_polygon(gx, gy, o.corners())
        return np.where(occ, 100, 0).astype(np.uint8), (xmin, ymin)

    def is_free(self, x, y, radius=0.0):
        """True when a disc of `radius` [m] at (x, y) touches no wall, rack or enabled obstacle."""
        if not _points_in_polygon(np.array([x]), np.array([y]), self.outline)[0]:
            return False
        segs = self.segments()
        return bool(_point_segment_distance(x, y, segs).min() > radius) if len(segs) else True


# --------------------------------------------------------------------- geometry helpers
def _polygon_segments(pts):
    return [(pts[i][0], pts[i][1], pts[(i + 1) % len(pts)][0], pts[(i + 1) % len(pts)][1]) for i in range(len(pts))]


def _wall_polygon(w):
    dx, dy = w.end[0] - w.start[0], w.end[1] - w.start[1]
    n = math.hypot(dx, dy) or 1.0
    ox, oy = -dy / n * w.thickness / 2, dx / n * w.thickness / 2
    return [(w.start[0] + ox, w.start[1] + oy), (w.end[0] + ox, w.end[1] + oy),
            (w.end[0] - ox, w.end[1] - oy), (w.start[0] - ox, w.start[1] - oy)]


def _box_segments_from_wall(w):
    return _polygon_segments(_wall_polygon(w))


def _points_in_polygon(x, y, poly):
    """Even-odd rule, vectorised over arrays x, y of the same shape."""
    inside = np.zeros(np.shape(x), dtype=bool)
    n = len(poly)
    for i in range(n):
        x0, y0 = poly[i]
        x1, y1 = poly[(i + 1) % n]
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xint = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xint)
    return inside


def _point_segment_distance(px, py, segs):
    x0, y0, x1, y1 = segs[:, 0], segs[:, 1], segs[:, 2], segs[:, 3]
    dx, dy = x1 - x0, y1 - y0
    L2 = dx * dx + dy * dy
    t = np.clip(np.where(L2 > 0, ((px - x0) * dx + (py - y0) * dy) / np.where(L2 > 0, L2, 1), 0), 0, 1)
    return np.hypot(x0 + t * dx - px, y0 + t * dy - py)


# --------------------------------------------------------------------- loading
class _Reader:
    """Reads typed values out of the YAML tree, naming file and key in every error."""

    def __init__(self, source):
        self.source = source

    def fail(self, key, expected, got):
        raise WorldError(f"{self.source}: key '{key}': expected {expected}, got {got!r}")

    def get(self, d, key, path, kind, default=..., expected=None):
        full = f"{path}.{key}" if path else key
        if not isinstance(d, dict):
            self.fail(path or "<top>", "a mapping", d)
        if key not in d:
            if default is ...:
                raise WorldError(f"{self.source}: key '{full}' is missing ({expected or kind.__name__} expected)")
            return default
        v = d[key]
        if kind is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(full, expected or "a finite number", v)
            return float(v)
        if kind is int:
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(full, expected or "an integer", v)
            return v
        if kind is bool:
            if not isinstance(v, bool):
                self.fail(full, expected or "true or false", v)
            return v
        if kind is str:
            if not isinstance(v, str) or not v:
                self.fail(full, expected or "a non-empty string", v)
            return v
        if kind is list:
            if not isinstance(v, list):
                self.fail(full, expected or "a list", v)
            return v
        if kind is dict:
            if not isinstance(v, dict):
                self.fail(full, expected or "a mapping", v)
            return v
        raise TypeError(kind)

    def numbers(self, v, n, key):
        if (not isinstance(v, (list, tuple)) or len(v) != n
                or not all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in v)):
            self.fail(key, f"a list of {n} numbers", v)
        return tuple(float(a) for a in v)

    def pose(self, v, key):
        x, y, yaw = self.numbers(v, 3, key)
        return Pose2D(x, y, yaw)

    def polygon(self, v, key, min_points=3):
        if not isinstance(v, list) or len(v) < min_points:
            self.fail(key, f"a list of at least {min_points} [x, y] points", v)
        return [self.numbers(p, 2, f"{key}[{i}]") for i, p in enumerate(v)]


def parse_world(data, source="<memory>"):
    """Build a validated World from the parsed YAML tree `data`; raises WorldError."""
    r = _Reader(source)
    if not isinstance(data, dict):
        raise WorldError(f"{source}: expected a YAML mapping at the top level, got {type(data).__name__}")
    name = r.get(data, "name", "", str)
    outline = r.polygon(r.get(data, "floor", "", dict).get("outline"), "floor.outline")
    world = World(name=name, outline=outline, source=source,
                  description=str(data.get("description", "")),
                  block_width=r.get(data, "block_width", "", float, BLOCK_WIDTH_M))
    if world.block_width <= 0:
        r.fail("block_width", "a positive width [m]", world.block_width)
    if "start_pose" in data:
        world.start_pose = r.pose(data["start_pose"], "start_pose")

    for i, w in enumerate(r.get(data, "walls", "", list, [])):
        p = f"walls[{i}]"
        world.walls.append(Wall(id=str(w.get("id", f"wall_{i}")) if isinstance(w, dict) else "",
                                start=r.numbers(r.get(w, "from", p, list), 2, f"{p}.from"),
                                end=r.numbers(r.get(w, "to", p, list), 2, f"{p}.to"),
                                thickness=r.get(w, "thickness", p, float, 0.10)))

    rack_ids = set()
    for i, rk in enumerate(r.get(data, "racks", "", list, [])):
        p = f"racks[{i}]"
        rid = r.get(rk, "id", p, str)
        if rid in rack_ids:
            r.fail(f"{p}.id", "a unique rack id", rid)
        rack_ids.add(rid)
        length, depth, height = r.numbers(r.get(rk, "size", p, list), 3, f"{p}.size")
        if min(length, depth, height) <= 0:
            r.fail(f"{p}.size", "positive [length, depth, height] in metres", rk["size"])
        shelves = r.get(rk, "shelf_heights", p, list)
        shelves = r.numbers(shelves, len(shelves), f"{p}.shelf_heights") if shelves else ()
        if not shelves or list(shelves) != sorted(shelves) or shelves[0] < 0 or shelves[-1] > height:
            r.fail(f"{p}.shelf_heights", f"increasing heights between 0 and the rack height {height} m", shelves)
        faces = tuple(r.get(rk, "faces", p, list, list(RACK_SIDES)))
        if not faces or any(f not in RACK_SIDES for f in faces):
            r.fail(f"{p}.faces", f"a non-empty list of {RACK_SIDES}", list(faces))
        world.racks.append(Rack(id=rid, pose=r.pose(r.get(rk, "pose", p, list), f"{p}.pose"), length=length,
                                depth=depth, height=height, shelf_heights=shelves, faces=faces))

    zone_names = set()
    for i, z in enumerate(r.get(data, "zones", "", list, [])):
        p = f"zones[{i}]"
        zname = r.get(z, "name", p, str)
        if zname in zone_names:
            r.fail(f"{p}.name", "a unique zone name", zname)
        zone_names.add(zname)
        area = tuple(r.polygon(z["area"], f"{p}.area")) if "area" in z else ()
        marker = r.pose(z["marker"], f"{p}.marker") if "marker" in z else None
        world.zones.append(Zone(name=zname, qr_payload=r.get(z, "qr_payload", p, str),
                                start=r.pose(r.get(z, "start", p, list), f"{p}.start"),
                                end=r.pose(r.get(z, "end", p, list), f"{p}.end"), area=area, marker=marker))
    payloads = [z.qr_payload for z in world.zones]
    if len(set(payloads)) != len(payloads):
        r.fail("zones[].qr_payload", "a different QR payload for each zone", payloads)

    for i, o in enumerate(r.get(data, "obstacles", "", list, [])):
        p = f"obstacles[{i}]"
        size = r.numbers(r.get(o, "size", p, list), 2, f"{p}.size")
        if min(size) <= 0:
            r.fail(f"{p}.size", "a positive [length, width] in metres", list(size))
        world.obstacles.append(Obstacle(id=r.get(o, "id", p, str), pose=r.pose(r.get(o, "pose", p, list), f"{p}.pose"),
                                        size=size, height=r.get(o, "height", p, float, 1.0),
                                        movable=r.get(o, "movable", p, bool, False),
                                        enabled=r.get(o, "enabled", p, bool, True)))

    world.items = _parse_items(r, data.get("items", []), rack_ids, zone_names)
    return world


def _parse_items(r, items, rack_ids, zone_names):
    """Items as a list of mappings, or compactly as `{columns: [...], rows: [[...], ...]}`."""
    if isinstance(items, dict):
        cols = r.get(items, "columns", "items", list)
        defaults = r.get(items, "defaults", "items", dict, {})
        unknown = (set(cols) | set(defaults)) - set(ITEM_KEYS)
        if unknown:
            r.fail("items.columns", f"item keys among {list(ITEM_KEYS)}", sorted(unknown))
        need = {"epc", "x", "y", "z", "material"}
        if not need <= set(cols) | set(defaults):
            r.fail("items.columns", f"a list including {sorted(need)} (or items.defaults for them)", cols)
        rows = r.get(items, "rows", "items", list)
        items = []
        for i, row in enumerate(rows):
            if not isinstance(row, list) or len(row) != len(cols):
                r.fail(f"items.rows[{i}]", f"a list of {len(cols)} values ({', '.join(cols)})", row)
            items.append(dict(defaults, **dict(zip(cols, row))))
    elif not isinstance(items, list):
        r.fail("items", "a list of items or {columns, rows}", type(items).__name__)
    out = []
    seen = set()
    for i, it in enumerate(items):
        p = f"items[{i}]"
        epc = r.get(it, "epc", p, str)
        if not all(c in "0123456789ABCDEF" for c in epc) or len(epc) % 2:
            r.fail(f"{p}.epc", "upper-case hex with an even number of digits (e.g. SGTIN-96, 24 digits)", epc)
        if epc in seen:
            r.fail(f"{p}.epc", "an EPC not used by another item", epc)
        seen.add(epc)
        material = r.get(it, "material", p, str)
        if material not in MATERIALS:
            r.fail(f"{p}.material", f"one of {', '.join(MATERIALS)}", material)
        block = str(it.get("block", "") or "")
        if block:
            try:
                b = Block.parse(block)
            except ValueError:
                r.fail(f"{p}.block", "rack:side:row:column", block)
            if b.rack not in rack_ids or b.side not in RACK_SIDES:
                r.fail(f"{p}.block", "a block of a rack defined in racks", block)
        zone = str(it.get("zone", "") or "")
        if zone and zone not in zone_names:
            r.fail(f"{p}.zone", f"one of the zones {sorted(zone_names)}", zone)
        out.append(Item(epc=epc, x=r.get(it, "x", p, float), y=r.get(it, "y", p, float), z=r.get(it, "z", p, float),
                        material=material, block=block, zone=zone,
                        reference=r.get(it, "reference", p, bool, False)))
    return out


def known_worlds(worlds_dir=WORLDS_DIR):
    if not os.path.isdir(worlds_dir):
        return []
    return sorted(f[:-5] for f in os.listdir(worlds_dir) if f.endswith(".yaml"))


def world_path(name_or_path, worlds_dir=WORLDS_DIR):
    """Resolve a world name (`library_aisle`) or a path to a YAML file; unknown names list the known ones."""
    if os.path.sep in name_or_path or name_or_path.endswith(".yaml"):
        if not os.path.isfile(name_or_path):
            raise WorldError(f"world file '{name_or_path}' does not exist")
        return name_or_path
    path = os.path.join(worlds_dir, name_or_path + ".yaml")
    if not os.path.isfile(path):
        known = ", ".join(known_worlds(worlds_dir)) or "none"
        raise WorldError(f"unknown world '{name_or_path}'; known worlds: {known}")
    return path


def load_world(name_or_path, worlds_dir=WORLDS_DIR):
    """Load and validate a world by name or path; raises WorldError with file, key and expectation."""
    path = world_path(name_or_path, worlds_dir)
    try:
        with open(path) as f:
            data = yaml.load(f, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as e:
        raise WorldError(f"{path}: not valid YAML: {e}") from e
    return parse_world(data, source=path)


def dump_world(world, path):
    """Write a World as YAML (items in the compact columns/rows form)."""
    data = {
        "name": world.name,
        "description": world.description,
        "block_width": world.block_width,
        "start_pose": _rl(world.start_pose.as_list()),
        "floor": {"outline": [_rl(p) for p in world.outline]},
        "walls": [{"id": w.id, "from": _rl(w.start), "to": _rl(w.end), "thickness": w.thickness}
                  for w in world.walls],
        "racks": [{"id": rk.id, "pose": _rl(rk.pose.as_list()), "size": _rl([rk.length, rk.depth, rk.height]),
                   "shelf_heights": _rl(rk.shelf_heights), "faces": list(rk.faces)} for rk in world.racks],
        "zones": [dict({"name": z.name, "qr_payload": z.qr_payload, "start": _rl(z.start.as_list()),
                        "end": _rl(z.end.as_list())},
                       **({"area": [_rl(p) for p in z.area]} if z.area else {}),
                       **({"marker": _rl(z.marker.as_list())} if z.marker else {})) for z in world.zones],
        "obstacles": [{"id": o.id, "pose": _rl(o.pose.as_list()), "size": _rl(o.size), "height": o.height,
                       "movable": o.movable, "enabled": o.enabled} for o in world.obstacles],
        "items": _compact_items(world.items),
    }
    with open(path, "w") as f:
        yaml.dump(data, f, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), default_flow_style=None,
                  sort_keys=False, width=200)


def _rl(values):
    """Floats rounded to 0.1 mm / 0.1 mrad for a readable file."""
    return [round(float(v), 4) for v in values]


def _compact_items(items):
    """Items in the compact form; a column whose value is the same for every item becomes a default."""
    columns = ["epc", "x", "y", "z", "material", "block", "zone", "reference"]
    values = {c: [getattr(i, c) for i in items] for c in columns}
    for c in ("x", "y", "z"):
        values[c] = [round(v, 4) for v in values[c]]
    defaults = {}
    for c in ("material", "block", "zone", "reference"):
        if items and len(set(values[c])) == 1:
            defaults[c] = values[c][0]
    kept = [c for c in columns if c not in defaults]
    out = {"columns": kept}
    if defaults:
        out["defaults"] = defaults
    out["rows"] = [list(row) for row in zip(*(values[c] for c in kept))] if items else []
    return out
