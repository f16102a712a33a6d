"""Parametric generator of simulated worlds (shelf racks, aisles, tagged items, zones), deterministic per seed.

A world is built from sections: a section is a row of parallel racks running along x, stacked along y
with aisles between them (the aisle of a section runs along x, between rack i and rack i+1). Items
stand on the shelves of the racks' faces, grouped in 0.90 m blocks (§6.1), with SGTIN-96 EPCs whose
GTIN names the SKU (books: GTIN from the ISBN, prefix 978, §5.2.1).

The shipped worlds (`SHIPPED`) are regenerated with

    tools/run python -m advanrobot_sim.worldgen --all --out src/advanrobot_sim/worlds

which also writes `sites/<world>/site.yaml` next to the worlds folder for every world with zones.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Tuple

import numpy as np
import yaml

from . import epc as epc_codec
from .world import (
    BLOCK_WIDTH_M,
    MATERIALS,
    Block,
    Item,
    Obstacle,
    Pose2D,
    Rack,
    World,
    WorldError,
    Zone,
    dump_world,
    parse_world,
)

#: Where an item's tag sits in its face [m]: depth behind the face (lo, hi) and height above the shelf (lo, hi).
#: Books: tag on the last pages (§5.2.1), so inside the book; garments: folded or hung near the front.
TAG_PLACEMENT = {
    "books": {"depth": (0.03, 0.16), "height": (0.05, 0.20), "pitch": 0.015},
    "apparel": {"depth": (0.02, 0.25), "height": (0.04, 0.30), "pitch": 0.02},
    "liquid": {"depth": (0.02, 0.25), "height": (0.03, 0.20), "pitch": 0.03},
    "metal_foil": {"depth": (0.02, 0.25), "height": (0.03, 0.20), "pitch": 0.03},
    "plastic": {"depth": (0.02, 0.25), "height": (0.03, 0.25), "pitch": 0.03},
    "cardboard": {"depth": (0.02, 0.25), "height": (0.03, 0.25), "pitch": 0.04},
}
#: Mean number of units of one SKU: a library holds mostly single copies, a store a few sizes per model.
UNITS_PER_SKU = {"books": 1.1, "apparel": 6.0, "liquid": 12.0, "metal_foil": 12.0, "plastic": 8.0, "cardboard": 4.0}


@dataclass(frozen=True)
class SectionSpec:
    """A row of `n_racks` parallel racks along x, stacked along +y from `origin` with aisles between them.

    Rack i spans x in [origin_x, origin_x + rack_length] and y from
    origin_y + i * (rack_depth + aisle_width). With `single_faced_ends`, the first rack only holds
    items on its front face (+y) and the last one only on its back face (-y), as against a wall.
    `face_counts` gives explicit item counts per (rack index, side), overriding the even split of
    `item_count`; `face_zones` gives a face's items another zone than `zone` ("" for none).
    `materials` is a tuple of (material, weight).
    """

    prefix: str
    origin: Tuple[float, float]
    n_racks: int
    rack_length: float
    rack_depth: float
    rack_height: float
    shelf_heights: Tuple[float, ...]
    aisle_width: float
    item_count: int
    materials: Tuple[Tuple[str, float], ...] = (("books", 1.0),)
    zone: str = ""
    single_faced_ends: bool = False
    face_counts: Tuple[Tuple[Tuple[int, str], int], ...] = ()
    face_weights: Tuple[Tuple[Tuple[int, str], float], ...] = ()
    face_zones: Tuple[Tuple[Tuple[int, str], str], ...] = ()
    build_racks: bool = True  # False: the racks are those of an earlier section with the same prefix and geometry

    def rack_y0(self, i):
        """South edge (min y) of rack i [m]."""
        return self.origin[1] + i * (self.rack_depth + self.aisle_width)

    def aisle_center_y(self, i):
        """Centre line (y) of the aisle between rack i and rack i + 1 [m]."""
        return self.rack_y0(i) + self.rack_depth + self.aisle_width / 2

    @property
    def width(self):
        """Extent of the section along y [m]."""
        return self.n_racks * self.rack_depth + (self.n_racks - 1) * self.aisle_width

    def faces(self, i):
        if self.n_racks > 1 and self.single_faced_ends:
            if i == 0:
                return ("front",)
            if i == self.n_racks - 1:
                return ("back",)
        return ("front", "back")


@dataclass(frozen=True)
class ZoneSpec:
    name: str
    start: Tuple[float, float, float]
    end: Tuple[float, float, float]
    area: Tuple[Tuple[float, float], ...] = ()
    marker_ahead_m: float = 1.0  # the QR code hangs this far ahead of the start pose, facing it


@dataclass(frozen=True)
class WorldSpec:
    name: str
    description: str
    outline: Tuple[Tuple[float, float], ...]
    sections: Tuple[SectionSpec, ...]
    start_pose: Tuple[float, float, float]
    zones: Tuple[ZoneSpec, ...] = ()
    obstacles: Tuple[dict, ...] = ()
    reference_per_row: int = 0  # reference items per shelf height (§6.3: 4 per height, 24 in all)
    seed: int = 1
    extra: dict = field(default_factory=dict)  # target figures, kept for the tests and the docs


# ----------------------------------------------------------------------------- generation
def generate(spec, seed=None):
    """Build the World of `spec`; the same spec and seed always give the same world."""
    seed = spec.seed if seed is None else seed
    rng = np.random.default_rng(seed)
    world = World(name=spec.name, outline=[tuple(p) for p in spec.outline], description=spec.description,
                  start_pose=Pose2D(*spec.start_pose), source=f"<worldgen {spec.name} seed={seed}>")
    for sec in spec.sections:
        for m, _ in sec.materials:
            if m not in MATERIALS:
                raise WorldError(f"{world.source}: section '{sec.prefix}': unknown material '{m}'; "
                                 f"expected one of {', '.join(MATERIALS)}")
        for i in range(sec.n_racks if sec.build_racks else 0):
            world.racks.append(Rack(
                id=f"{sec.prefix}{i + 1:02d}",
                pose=Pose2D(sec.origin[0] + sec.rack_length / 2, sec.rack_y0(i) + sec.rack_depth / 2, 0.0),
                length=sec.rack_length, depth=sec.rack_depth, height=sec.rack_height,
                shelf_heights=tuple(sec.shelf_heights), faces=sec.faces(i)))
    for z in spec.zones:
        start = Pose2D(*z.start)
        marker = Pose2D(start.x + z.marker_ahead_m * math.cos(start.yaw),
                        start.y + z.marker_ahead_m * math.sin(start.yaw), _wrap(start.yaw + math.pi))
        world.zones.append(Zone(name=z.name, qr_payload=f"ADVANROBOT:{spec.name}:{z.name}", start=start,
                                end=Pose2D(*z.end), area=tuple(z.area), marker=marker))
    for o in spec.obstacles:
        world.obstacles.append(Obstacle(id=o["id"], pose=Pose2D(*o["pose"]), size=tuple(o["size"]),
                                        height=o.get("height", 1.0), movable=o.get("movable", False),
                                        enabled=o.get("enabled", True)))
    serials = _SerialSource()
    for sec in spec.sections:
        world.items.extend(_section_items(sec, rng, serials))
    if spec.reference_per_row:
        world.items = _mark_reference(world.items, spec.reference_per_row, rng)
    return world


class _SerialSource:
    """Unique serial numbers across a world (10-digit library ids, §5.2.1) and unique SKU numbers."""

    def __init__(self):
        self.next_serial = 2_000_000_000
        self.next_sku = 0

    def serial(self, n):
        out = np.arange(self.next_serial, self.next_serial + n, dtype=np.int64)
        self.next_serial += n
        return out

    def skus(self, n):
        out = np.arange(self.next_sku, self.next_sku + n)
        self.next_sku += n
        return out


def _gtin_of_sku(material, sku):
    """GTIN-14 of SKU number `sku`: books get an ISBN (978-84-...), other goods a company prefix 84xxxxx."""
    if material == "books":
        publisher, title = divmod(int(sku), 100_000)
        return epc_codec.isbn13_gtin14(f"97884{publisher % 100:02d}{title:05d}")
    company, ref = divmod(int(sku), 100_000)
    return epc_codec.gtin14(f"084{10_000 + company % 90_000:05d}{ref:05d}")  # indicator 0, prefix 84xxxxx


def _section_items(sec, rng, serials):
    faces = [(i, side) for i in range(sec.n_racks) for side in sec.faces(i)]
    explicit = dict(sec.face_counts)
    weights = dict(sec.face_weights)
    zones = dict(sec.face_zones)
    rest = [f for f in faces if f not in explicit]
    remaining = sec.item_count - sum(explicit.values())
    if remaining < 0 or (remaining and not rest):
        raise WorldError(f"section '{sec.prefix}': face_counts ({sum(explicit.values())}) do not fit item_count "
                         f"{sec.item_count}")
    w = np.array([weights.get(f, 1.0) for f in rest], dtype=float)
    counts = dict(explicit)
    if rest:
        counts.update(zip(rest, _split(remaining, w / w.sum())))
    names = [m for m, _ in sec.materials]
    mw = np.array([p for _, p in sec.materials], dtype=float)
    n_cols = max(1, int(round(sec.rack_length / BLOCK_WIDTH_M)))
    items = []
    for rack_i, side in faces:
        n = counts[(rack_i, side)]
        if n == 0:
            continue
        rack_id = f"{sec.prefix}{rack_i + 1:02d}"
        mats = rng.choice(len(names), size=n, p=mw / mw.sum())
        # Items per block: uneven fill, as books are "distributed arbitrarily on shelves" (§6.1).
        n_rows = len(sec.shelf_heights)
        block_w = rng.gamma(3.0, 1.0, size=n_rows * n_cols)
        col_width = np.array([min(BLOCK_WIDTH_M, sec.rack_length - c * BLOCK_WIDTH_M) for c in range(n_cols)] * n_rows)
        block_w *= col_width
        per_block = _split(n, block_w / block_w.sum())
        pitch = min(TAG_PLACEMENT[names[m]]["pitch"] for m in set(mats.tolist()))
        capacity = np.floor(col_width / pitch).astype(int)
        per_block = _respect_capacity(per_block, capacity, sec.prefix, rack_id, side)
        k = 0
        y_face = sec.rack_y0(rack_i) + (sec.rack_depth if side == "front" else 0.0)
        inward = -1.0 if side == "front" else 1.0
        for b, nb in enumerate(per_block):
            if nb == 0:
                continue
            row, col = divmod(b, n_cols)
            x0 = sec.origin[0] + col * BLOCK_WIDTH_M
            slot = col_width[b] / nb
            xs = x0 + (np.arange(nb) + 0.5) * slot + rng.uniform(-0.3, 0.3, nb) * slot
            shelf = sec.shelf_heights[row]
            top = sec.shelf_heights[row + 1] if row + 1 < n_rows else sec.rack_height
            for j in range(nb):
                material = names[mats[k]]
                place = TAG_PLACEMENT[material]
                depth = rng.uniform(*place["depth"])
                depth = min(depth, sec.rack_depth / 2 - 0.01) if len(sec.faces(rack_i)) == 2 else depth
                z = min(shelf + rng.uniform(*place["height"]), top - 0.02)
                zone = zones.get((rack_i, side), sec.zone)
                items.append((material, float(xs[j]), y_face + inward * depth, float(z),
                              Block(rack_id, side, row + 1, col + 1).id, zone))
                k += 1
    # SKUs and EPCs: consecutive items on a shelf often share a SKU (sizes of one model).
    out = []
    by_material = {}
    for idx, it in enumerate(items):
        by_material.setdefault(it[0], []).append(idx)
    epcs = [""] * len(items)
    for material, idxs in by_material.items():
        n_sku = max(1, int(math.ceil(len(idxs) / UNITS_PER_SKU[material])))
        sku_ids = serials.skus(n_sku)
        # sorted draws keep units of a SKU next to each other on the shelf
        which = np.sort(rng.integers(0, n_sku, size=len(idxs)))
        ser = serials.serial(len(idxs))
        for j, idx in enumerate(idxs):
            epcs[idx] = epc_codec.sgtin96_hex(_gtin_of_sku(material, sku_ids[which[j]]), int(ser[j]))
    for idx, (material, x, y, z, block, zone) in enumerate(items):
        out.append(Item(epc=epcs[idx], x=round(x, 4), y=round(y, 4), z=round(z, 4), material=material,
                        block=block, zone=zone))
    return out


def _split(n, p):
    """Split the integer n into len(p) non-negative parts proportional to p (largest remainders)."""
    raw = n * np.asarray(p, dtype=float)
    base = np.floor(raw).astype(int)
    short = n - int(base.sum())
    if short:
        base[np.argsort(-(raw - base), kind="stable")[:short]] += 1
    return base


def _respect_capacity(per_block, capacity, prefix, rack_id, side):
    per_block = per_block.copy()
    over = int(np.maximum(per_block - capacity, 0).sum())
    per_block = np.minimum(per_block, capacity)
    while over:
        room = capacity - per_block
        if room.sum() == 0:
            raise WorldError(f"section '{prefix}': face {rack_id}:{side} cannot hold its items "
                             f"({int(capacity.sum())} fit); lower item_count or enlarge the racks")
        take = _split(min(over, int(room.sum())), room / room.sum())
        take = np.minimum(take, room)
        per_block += take
        over -= int(take.sum())
    return per_block


def _mark_reference(items, per_row, rng):
    rows = {}
    for i, it in enumerate(items):
        if it.block:
            rows.setdefault(Block.parse(it.block).row, []).append(i)
    chosen = set()
    for _, idxs in sorted(rows.items()):
        chosen.update(int(i) for i in rng.choice(idxs, size=min(per_row, len(idxs)), replace=False))
    return [Item(**{**it.__dict__, "reference": True}) if i in chosen else it for i, it in enumerate(items)]


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _rect(x0, y0, x1, y1):
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


# ----------------------------------------------------------------------------- shipped worlds
LIBRARY_SHELVES = (0.05, 0.40, 0.75, 1.10, 1.45, 1.80)  # six shelf heights (§6.3.2: "each of the six shelves heights")


def library_aisle_spec():
    """Table 5.2: 3,115 books, aisle 1.05 m, A = 12 m², 260 items/m², 5 m of aisle; neighbouring aisles labelled."""
    aisle, depth, length = 1.05, 0.675, 5.0   # 5 m × (1.05 + 2 × 0.675) = 12.0 m²
    y0 = -aisle / 2 - depth
    sec = SectionSpec(prefix="L", origin=(0.0, y0), n_racks=2, rack_length=length, rack_depth=depth,
                      rack_height=2.2, shelf_heights=LIBRARY_SHELVES, aisle_width=aisle, item_count=3115 + 2 * 700,
                      zone="", face_counts=(((0, "front"), 1557), ((1, "back"), 1558),
                                            ((0, "back"), 700), ((1, "front"), 700)),
                      face_zones=(((0, "front"), "aisle"), ((1, "back"), "aisle")))
    outer = -y0 + aisle  # the neighbouring aisles, one each side, bounded by walls
    return WorldSpec(
        name="library_aisle",
        description="Verification setting of thesis Table 5.2: one 5 m library aisle (1.05 m wide) between two "
                    "double-sided racks of six shelves; the 3,115 books of zone 'aisle' face it (12 m², 260 "
                    "items/m²); the racks' other faces, in the neighbouring aisles, carry 1,400 labelled books "
                    "that belong to no zone.",
        outline=_rect(-1.5, -outer, length + 1.5, outer),
        sections=(sec,), start_pose=(-0.8, 0.0, 0.0),
        zones=(ZoneSpec("aisle", start=(-0.8, 0.0, 0.0), end=(length + 0.8, 0.0, 0.0),
                        area=_rect(0.0, y0, length, -y0)),),
        obstacles=({"id": "trolley", "pose": (length / 2, 0.0, 0.0), "size": (0.6, 0.4), "height": 1.0,
                    "movable": True, "enabled": False},),
        seed=5_2,
        extra={"zone_items": 3115, "aisle_width": aisle, "area_m2": 12.0, "aisle_length_m": length})


def library_full_spec():
    """§6.1: about 7,000 books in 240 blocks over five racks and four aisles; 24 reference books (4 per height)."""
    aisle, depth, length = 1.05, 0.675, 4.5
    sec = SectionSpec(prefix="R", origin=(0.0, 0.0), n_racks=5, rack_length=length, rack_depth=depth,
                      rack_height=2.2, shelf_heights=LIBRARY_SHELVES, aisle_width=aisle, item_count=7000,
                      zone="library", single_faced_ends=True,
                      # "the aisle initially labelled ... presents a higher density of books" (§6.1)
                      face_weights=(((0, "front"), 1.6), ((1, "back"), 1.6)))
    return WorldSpec(
        name="library_full",
        description="Library of the location dataset (thesis §6.1): 7,000 books on five racks (six shelves, "
                    "0.90 m blocks, 240 blocks) along four 1.05 m aisles; the first aisle is denser; 24 "
                    "reference books, 4 per shelf height (§6.3.2).",
        outline=_rect(-1.5, -0.05, length + 1.5, sec.width + 0.05),
        sections=(sec,), start_pose=(-0.8, sec.aisle_center_y(0), 0.0),
        zones=(ZoneSpec("library", start=(-0.8, sec.aisle_center_y(0), 0.0),
                        end=(length + 0.8, sec.aisle_center_y(3), 0.0), area=_rect(0.0, 0.0, length, sec.width)),),
        reference_per_row=4, seed=6_1,
        extra={"items": 7000, "blocks": 240, "aisle_width": aisle, "reference": 24})


STORE_TABLE_5_8 = (
    # zone, items, aisle width [m], area [m²], aisle length [m], aisles
    ("zone_a", 2300, 0.95, 140.0, 72.0, 8),
    ("zone_b", 6000, 0.80, 262.0, 160.0, 16),
    ("zone_c", 16500, 0.65, 232.0, 149.0, 16),
)


def store_zones_spec():
    """Table 5.8: three zones (jeans, men's dresses, underwear) with the table's counts, aisles, areas, lengths."""
    corridor, main = 1.0, 1.2  # end corridors of each zone, main corridor along the zones' south side
    sections, zones, x0 = [], [], 0.0
    starts = []
    extra = {}
    for k, (name, count, aisle, area, length, n_aisles) in enumerate(STORE_TABLE_5_8):
        rack_len = length / n_aisles
        width = area / (rack_len + 2 * corridor)           # zone area = (aisles + end corridors) × width
        depth = (width - n_aisles * aisle) / (n_aisles + 1)
        sec = SectionSpec(prefix="ABC"[k], origin=(x0 + corridor, 0.0), n_racks=n_aisles + 1, rack_length=rack_len,
                          rack_depth=depth, rack_height=1.8, shelf_heights=(0.15, 0.55, 0.95, 1.35),
                          aisle_width=aisle, item_count=count, materials=(("apparel", 1.0),), zone=name,
                          single_faced_ends=True)
        sections.append(sec)
        starts.append((x0 + corridor / 2, -main / 2, math.pi / 2))
        zones.append((name, _rect(x0, 0.0, x0 + rack_len + 2 * corridor, width)))
        extra[name] = {"items": count, "aisle_width": aisle, "area_m2": area, "aisle_length_m": length}
        x0 += rack_len + 2 * corridor
    ends = [*starts[1:], (x0 - corridor / 2, -main / 2, 0.0)]
    top = max(s.width for s in sections)
    return WorldSpec(
        name="store_zones",
        description="Three store zones shaped like thesis Table 5.8 (jeans, men's dresses, women's underwear), "
                    "side by side along a 1.2 m main corridor, each with 1 m end corridors. Zone C's 0.65 m "
                    "aisles are narrower than the base can enter; the robot reads them from the corridors.",
        outline=_rect(0.0, -main, x0, top),
        sections=tuple(sections), start_pose=starts[0],
        zones=tuple(ZoneSpec(n, start=s, end=e, area=a) for (n, a), s, e in zip(zones, starts, ends)),
        obstacles=({"id": "cart", "pose": (x0 / 2, -main / 2, 0.0), "size": (0.8, 0.5), "movable": True,
                    "enabled": False},),
        seed=5_8, extra=extra)


def demo_store_spec():
    """Three small linked zones (a few hundred items each) that the robot inventories in about a minute each."""
    corridor, aisle, depth, length = 1.2, 1.0, 0.6, 6.3
    sec_kw = {"n_racks": 4, "rack_length": length, "rack_depth": depth, "rack_height": 2.0,
              "shelf_heights": (0.15, 0.55, 0.95, 1.35, 1.75), "aisle_width": aisle, "single_faced_ends": True}
    # Items of zone k face aisle k: the front face of rack k and the back face of rack k + 1.
    counts = (300, 300, 300)
    mats = ((("apparel", 1.0),), (("books", 1.0),), (("cardboard", 0.5), ("plastic", 0.3), ("liquid", 0.2)))
    sections = []
    for k in range(3):
        # one SectionSpec per zone keeps materials per zone; all share the same rack geometry
        sections.append(SectionSpec(prefix="S", origin=(corridor, 0.0), item_count=counts[k], materials=mats[k],
                                    zone=f"zone_{k + 1}", build_racks=k == 0, face_counts=tuple(
                                        ((i, s), (counts[k] // 2 + counts[k] % 2 if s == "front" else counts[k] // 2)
                                         if (i, s) in ((k, "front"), (k + 1, "back")) else 0)
                                        for i in range(4) for s in (("front",) if i == 0 else ("back",) if i == 3
                                                                    else ("front", "back"))), **sec_kw))
    geo = sections[0]
    ys = [geo.aisle_center_y(k) for k in range(3)]
    west, east = corridor / 2, corridor + length + corridor / 2
    poses = [(west, ys[0], 0.0), (east, ys[1], math.pi), (west, ys[2], 0.0), (east, ys[2], 0.0)]
    zones = tuple(ZoneSpec(f"zone_{k + 1}", start=poses[k], end=poses[k + 1],
                           area=_rect(corridor, geo.rack_y0(k) + depth / 2, corridor + length,
                                      geo.rack_y0(k + 1) + depth / 2)) for k in range(3))
    return WorldSpec(
        name="demo_store",
        description="Demo store: three linked zones (apparel, books, household goods), 300 items each, along "
                    "1.0 m aisles between 6.3 m racks; each zone's end is the next zone's start.",
        outline=_rect(0.0, 0.0, 2 * corridor + length, geo.width),
        sections=tuple(sections), start_pose=poses[0], zones=zones,
        obstacles=({"id": "blocker_zone_2", "pose": (corridor + length / 2, ys[1], 0.0), "size": (0.5, 0.5),
                    "movable": True, "enabled": False},),
        seed=2026, extra={"zone_items": 300, "aisle_width": aisle})


SHIPPED = {
    "demo_store": demo_store_spec,
    "library_aisle": library_aisle_spec,
    "library_full": library_full_spec,
    "store_zones": store_zones_spec,
}


def generate_shipped(name, seed=None):
    if name not in SHIPPED:
        raise WorldError(f"unknown world '{name}'; the generator knows: {', '.join(sorted(SHIPPED))}")
    return generate(SHIPPED[name](), seed)


def site_dict(world):
    """The site file of a world with zones (docs/ARCHITECTURE.md "File formats"). Each zone lists its product
    types (`products`: the GTIN-14 of its SGTIN items), the filter by which every tool tells the zone's own items
    from the other zones' read through the racks (inventory_assessment.zone_result)."""
    products = {}
    for item in world.items:
        if item.zone:
            try:
                products.setdefault(item.zone, set()).add(epc_codec.decode_sgtin96(item.epc)[0])
            except ValueError:   # not an SGTIN: no product type to list
                continue
    return {"site": world.name, "zones": [
        {"name": z.name, "qr_payload": z.qr_payload, "start": _r(z.start.as_list()), "end": _r(z.end.as_list()),
         **({"marker": _r(z.marker.as_list())} if z.marker else {}),
         **({"products": sorted(products[z.name])} if products.get(z.name) else {})} for z in world.zones]}


def _r(values):
    return [round(float(v), 4) for v in values]


def write_world(world, out_dir, sites_dir=None):
    """Write `<out_dir>/<name>.yaml` and, when the world has zones, `<sites_dir>/<name>/site.yaml`."""
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, world.name + ".yaml")
    dump_world(world, path)
    with open(path) as f:  # what we ship must load
        parse_world(yaml.load(f, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)), source=path)
    written = [path]
    if world.zones and sites_dir:
        site_dir = os.path.join(sites_dir, world.name)
        os.makedirs(site_dir, exist_ok=True)
        site_path = os.path.join(site_dir, "site.yaml")
        with open(site_path, "w") as f:
            f.write(f"# Site of the simulated world '{world.name}', written by advanrobot_sim.worldgen.\n")
            yaml.safe_dump(site_dict(world), f, sort_keys=False, default_flow_style=None)
        written.append(site_path)
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m advanrobot_sim.worldgen", description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", help=f"worlds to generate, among {', '.join(sorted(SHIPPED))}")
    ap.add_argument("--all", action="store_true", help="generate every shipped world")
    ap.add_argument("--out", required=True, help="folder of the world YAML files")
    ap.add_argument("--sites", help="folder of the site files (default: 'sites' next to --out)")
    ap.add_argument("--seed", type=int, help="override the world's own seed")
    args = ap.parse_args(argv)
    names = sorted(SHIPPED) if args.all else args.names
    if not names:
        ap.error("name a world or pass --all")
    sites = args.sites or os.path.join(os.path.dirname(os.path.abspath(args.out)), "sites")
    try:
        for name in names:
            world = generate_shipped(name, args.seed)
            for p in write_world(world, args.out, sites):
                print(f"{name}: {len(world.items)} items, {len(world.blocks())} blocks -> {p}")
    except WorldError as e:
        print(f"worldgen: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
