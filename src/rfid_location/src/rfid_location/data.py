"""Domain data: the reads of a run with the pose of their antenna, and the ground truth of the items.

Everything is a plain numpy array so that 200,000 reads stay cheap. Files are written through `atomic_write`
(temp file, then rename), so an interrupted run never leaves a result that looks complete.
"""
from __future__ import annotations

import contextlib
import csv
import json
import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from .transforms import TfTree


class LocationError(Exception):
    """Bad input for a location study; the message says what was wrong and what to do next."""


@dataclass
class Reads:
    """One row per read with the antenna pose at the read's stamp, in the map frame."""

    stamp: np.ndarray          # [s]
    epc: np.ndarray            # upper-case hex strings
    antenna: np.ndarray        # antenna frame names, e.g. antenna_1_1
    rssi: np.ndarray           # [dBm]
    phase: np.ndarray          # [rad]
    frequency: np.ndarray      # [kHz]
    position: np.ndarray       # (n, 3) antenna position in the map [m]
    quat: np.ndarray           # (n, 4) antenna orientation in the map, x y z w

    def __len__(self):
        return len(self.stamp)

    def subset(self, mask):
        return Reads(*(getattr(self, f)[mask] for f in self.__dataclass_fields__))

    @staticmethod
    def empty():
        return Reads(np.zeros(0), np.zeros(0, dtype="U24"), np.zeros(0, dtype="U32"), np.zeros(0), np.zeros(0),
                     np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros((0, 4)))

    def antennas(self):
        """Antenna frames in a fixed order (eq. 6.7 concatenates sub-streams always in the same order)."""
        return sorted(set(self.antenna.tolist()))


@dataclass
class Run:
    """What a bag holds for location: the reads with poses, the tf tree and what was skipped."""

    reads: Reads
    tf: TfTree
    root_frame: str = "map"
    skipped: dict = field(default_factory=dict)   # reason -> number of reads without a pose
    topics: dict = field(default_factory=dict)    # topic -> message type, as found in the bag
    source: str = ""
    notes: list = field(default_factory=list)     # e.g. types read with a definition other than this tool's

    def summary(self):
        return {"source": self.source, "reads": len(self.reads), "tags": int(len(np.unique(self.reads.epc))),
                "antennas": self.reads.antennas(), "skipped_reads": dict(self.skipped),
                "skipped_total": int(sum(self.skipped.values()))}


@dataclass
class GroundTruth:
    """Item locations (map frame [m]), their block rack:side:row:column and the reference flag."""

    epc: np.ndarray
    position: np.ndarray       # (n, 3)
    block: np.ndarray          # strings, may be empty
    reference: np.ndarray      # bool

    def index(self):
        return {e: i for i, e in enumerate(self.epc.tolist())}

    def lookup(self, epcs):
        """Row indices of `epcs` (-1 for unknown ones)."""
        idx = self.index()
        return np.array([idx.get(e, -1) for e in epcs], dtype=np.int64)

    def subset(self, mask):
        return GroundTruth(self.epc[mask], self.position[mask], self.block[mask], self.reference[mask])


GT_COLUMNS = ("epc", "x", "y", "z", "block", "reference")


def read_csv_rows(path, need, what="file"):
    """[(line number, {lower-case column: stripped text})] of a CSV with a header row (line 1).

    Refuses, with a LocationError naming the file and the line, a missing or unreadable file, text that is not
    UTF-8, a file without rows, missing columns, and a row with fewer or more cells than the header.
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            text = f.read()
    except OSError as e:
        raise LocationError(f"cannot read the {what} '{path}': {e.strerror or e}; check the path") from e
    except UnicodeDecodeError as e:
        with open(path, "rb") as f:
            line = f.read(e.start).count(b"\n") + 1
        raise LocationError(f"{path}:{line}: byte 0x{e.object[e.start]:02x} is not UTF-8 text; save the {what} as "
                            "UTF-8 CSV") from e
    try:
        table = list(csv.reader(text.splitlines()))
    except csv.Error as e:
        raise LocationError(f"{path}: not a CSV file ({e}); save the {what} as CSV") from e
    if not table or not any(c.strip() for c in table[0]):
        raise LocationError(f"{path}:1: the {what} is empty; expected a header with the columns {','.join(need)}")
    header = [h.strip().lower() for h in table[0]]
    missing = [c for c in need if c not in header]
    if missing:
        raise LocationError(f"{path}:1: the {what} lacks the columns {','.join(missing)}; it has "
                            f"{','.join(header)}; expected {','.join(need)}")
    rows = []
    for n, cells in enumerate(table[1:], start=2):
        if not any(c.strip() for c in cells):
            continue
        if len(cells) != len(header):
            raise LocationError(f"{path}:{n}: {len(cells)} fields where the header has {len(header)}; fix or delete "
                                "the line")
        rows.append((n, {h: c.strip() for h, c in zip(header, cells) if h}))
    if not rows:
        raise LocationError(f"{path}: the {what} has a header but no rows")
    return rows


def number(path, line, row, column, finite=True):
    """float of row[column], or a LocationError naming file, line and column."""
    text = row.get(column, "")
    try:
        v = float(text)
    except ValueError:
        raise LocationError(f"{path}:{line}: column '{column}': '{text}' is not a number; fix or delete the "
                            "line") from None
    if finite and not np.isfinite(v):
        raise LocationError(f"{path}:{line}: column '{column}': '{text}' is not a finite number; fix or delete "
                            "the line")
    return v


def load_ground_truth(path):
    """Read a ground-truth CSV with the columns epc, x, y, z [m], block (rack:side:row:column), reference (0/1)."""
    rows = read_csv_rows(path, ("epc", "x", "y", "z"), "ground truth")
    pos = np.array([[number(path, n, r, k) for k in "xyz"] for n, r in rows], dtype=float).reshape(-1, 3)
    seen = {}
    for n, r in rows:
        e = r["epc"].upper()
        if not e:
            raise LocationError(f"{path}:{n}: column 'epc' is empty; fix or delete the line")
        if e in seen:
            raise LocationError(f"{path}:{n}: column 'epc': {e} is already on line {seen[e]}; keep one of them")
        seen[e] = n
        b = r.get("block", "")
        parts = b.rsplit(":", 3)
        if b and (len(parts) != 4 or not parts[2].isdigit() or not parts[3].isdigit()):
            raise LocationError(f"{path}:{n}: column 'block': '{b}' is not rack:side:row:column (e.g. R1:front:1:2); "
                                "fix it or leave it empty")
    ref = np.array([r.get("reference", "0").lower() in ("1", "true", "yes") for _n, r in rows], dtype=bool)
    return GroundTruth(np.array([r["epc"].upper() for _n, r in rows]), pos,
                       np.array([r.get("block", "") for _n, r in rows]), ref)


def save_ground_truth(gt, path):
    with atomic_write(path) as f:
        w = csv.writer(f)
        w.writerow(GT_COLUMNS)
        for e, p, b, r in zip(gt.epc, gt.position, gt.block, gt.reference):
            w.writerow([e, f"{p[0]:.4f}", f"{p[1]:.4f}", f"{p[2]:.4f}", b, int(bool(r))])


@contextlib.contextmanager
def atomic_write(path, mode="w"):
    """Open a temp file next to `path`; rename it onto `path` only when the block ends without an exception."""
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-" + os.path.basename(path) + "-")
    try:
        with os.fdopen(fd, mode, **({"newline": ""} if "b" not in mode else {})) as f:
            yield f
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a result file gets the usual permissions
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_json(obj, path):
    with atomic_write(path) as f:
        json.dump(obj, f, indent=2, default=_json_default)
        f.write("\n")


def write_csv(path, header, rows):
    with atomic_write(path) as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)
