"""Candidate cells of the Bayesian locator from the site's shelf geometry, never from the items' positions.

Two sources: the rack boxes of a world file (advanrobot_sim's YAML layout: `racks: [{pose: [x, y, yaw],
size: [length, depth, height]}]`, read here without importing advanrobot_sim) or of a CSV
`x,y,yaw,length,depth,height` (one rack a line, metres and radians); and, when no shelf geometry is given, the
cells near the reference tags (whose positions are known by definition): a site's items sit on the shelves that
hold its references. A cell is a candidate when it overlaps a rack box (not only when its centre is inside: an
item at a face of a rack sits in a cell whose centre may lie in the aisle).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .data import LocationError, number, read_csv_rows


@dataclass(frozen=True)
class RackBox:
    x: float
    y: float
    yaw: float
    length: float   # along the rack's local x [m]
    depth: float    # along local y [m]
    height: float   # from the floor [m]


def _load_yaml(path):
    """The parsed YAML file; a LocationError when not YAML. PyYAML is imported here: only a world file needs it."""
    try:
        import yaml
    except ImportError:
        raise LocationError(f"--shelves '{path}': reading a world file needs PyYAML (pip install PyYAML); or give a "
                            "CSV x,y,yaw,length,depth,height instead") from None
    load, errors = yaml.safe_load, (yaml.YAMLError,)
    try:
        with open(path, encoding="utf-8") as f:
            return load(f)
    except (OSError, UnicodeDecodeError) as e:
        raise LocationError(f"--shelves '{path}': not a readable world file ({type(e).__name__}); give the world "
                            "YAML or a CSV x,y,yaw,length,depth,height") from None
    except errors as e:
        raise LocationError(f"--shelves '{path}': not YAML ({_one_line(e)})") from None


def load_racks(path):
    """Rack boxes of a world file (.yaml/.yml) or of a CSV x,y,yaw,length,depth,height."""
    if path.lower().endswith((".yaml", ".yml")):
        data = _load_yaml(path)
        racks = data.get("racks") if isinstance(data, dict) else None
        if not racks or not isinstance(racks, list):
            raise LocationError(f"--shelves '{path}': no 'racks' list (each with pose [x, y, yaw] and size "
                                "[length, depth, height])")
        out = []
        for i, r in enumerate(racks):
            try:
                x, y, yaw = (float(v) for v in r["pose"])
                length, depth, height = (float(v) for v in r["size"])
            except (KeyError, TypeError, ValueError):
                raise LocationError(f"--shelves '{path}': racks[{i}] needs pose [x, y, yaw] and size [length, "
                                    "depth, height] in metres") from None
            out.append(_checked(RackBox(x, y, yaw, length, depth, height), f"--shelves '{path}': racks[{i}]"))
        return out
    rows = read_csv_rows(path, ["x", "y", "yaw", "length", "depth", "height"], "shelves CSV")
    out = [_checked(RackBox(*(number(path, n, row, c) for c in ("x", "y", "yaw", "length", "depth", "height"))),
                    f"{path}:{n}") for n, row in rows]
    if not out:
        raise LocationError(f"{path}: no rack rows; one line x,y,yaw,length,depth,height per rack")
    return out


def _one_line(e):
    return " ".join(str(e).split())[:200]


def _checked(box, where):
    if not all(np.isfinite([box.x, box.y, box.yaw, box.length, box.depth, box.height])) or \
            min(box.length, box.depth, box.height) <= 0:
        raise LocationError(f"{where}: length, depth and height must be positive finite metres")
    return box


def rack_cells(racks, resolution_m):
    """Centres of the cells (edge `resolution_m`, aligned as bayes.candidate_cells) that overlap a rack box."""
    res = float(resolution_m)
    out = []
    for b in racks:
        c, s = np.cos(b.yaw), np.sin(b.yaw)
        r = np.hypot(b.length, b.depth) / 2 + res
        ix = np.arange(np.floor((b.x - r) / res), np.ceil((b.x + r) / res) + 1)
        iy = np.arange(np.floor((b.y - r) / res), np.ceil((b.y + r) / res) + 1)
        iz = np.arange(0, np.ceil(b.height / res))
        gx, gy = np.meshgrid((ix + 0.5) * res, (iy + 0.5) * res, indexing="ij")
        lx = c * (gx - b.x) + s * (gy - b.y)      # the cell centre in the rack's frame
        ly = -s * (gx - b.x) + c * (gy - b.y)
        # a cell overlaps the box when its centre is within the box grown by half a cell (exact for yaw 0, 90°...)
        m = (np.abs(lx) <= b.length / 2 + res / 2) & (np.abs(ly) <= b.depth / 2 + res / 2)
        xy = np.column_stack([gx[m], gy[m]])
        for z in (iz + 0.5) * res:
            out.append(np.column_stack([xy, np.full(len(xy), z)]))
    if not out:
        return np.zeros((0, 3))
    return np.unique(np.round(np.concatenate(out), 9), axis=0)


def reference_cells(positions, resolution_m, radius_m=1.0):
    """Cells whose centre is within `radius_m` (horizontally) of a reference tag, at the references' heights
    (from the lowest to the highest reference's cell): a stand-in for the shelves when no geometry is given."""
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    if len(p) == 0:
        return np.zeros((0, 3))
    res = float(resolution_m)
    grow = np.array([radius_m, radius_m, 0.0])
    lo = np.floor((p.min(axis=0) - grow) / res)
    hi = np.floor((p.max(axis=0) + grow) / res)
    axes = [(np.arange(lo[d], hi[d] + 1) + 0.5) * res for d in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    d2 = ((g[:, None, :2] - p[None, :, :2]) ** 2).sum(axis=-1).min(axis=1)
    return g[d2 <= radius_m ** 2]
