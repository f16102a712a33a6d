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


def is_shelf_block(block):
    """True for a block `rack:side:row:column` (row and column whole numbers), whose neighbours are known."""
    parts = block.rsplit(":", 3)
    return len(parts) == 4 and all(parts[:2]) and parts[2].isdigit() and parts[3].isdigit()


def load_ground_truth(path):
    """Read a ground-truth CSV with the columns epc, x, y, z [m], block, reference (0/1).

    A block is any text (a group id of a handheld recording, a shelf name); `rack:side:row:column` blocks also
    have neighbours (the relaxed `along` and `3d` scores). x, y, z all empty: the item's position is not known
    (NaN), as in recordings whose ground truth is only a group per tag.
    """
    rows = read_csv_rows(path, ("epc", "x", "y", "z"), "ground truth")
    pos = np.array([[np.nan] * 3 if not any(r[k] for k in "xyz") else [number(path, n, r, k) for k in "xyz"]
                    for n, r in rows], dtype=float).reshape(-1, 3)
    seen = {}
    for n, r in rows:
        e = r["epc"].upper()
        if not e:
            raise LocationError(f"{path}:{n}: column 'epc' is empty; fix or delete the line")
        if e in seen:
            raise LocationError(f"{path}:{n}: column 'epc': {e} is already on line {seen[e]}; keep one of them")
        seen[e] = n
    ref = np.array([r.get("reference", "0").lower() in ("1", "true", "yes") for _n, r in rows], dtype=bool)
    return GroundTruth(np.array([r["epc"].upper() for _n, r in rows]), pos,
                       np.array([r.get("block", "") for _n, r in rows]), ref)


def save_ground_truth(gt, path):
    with atomic_write(path) as f:
        w = csv.writer(f)
        w.writerow(GT_COLUMNS)
        for e, p, b, r in zip(gt.epc, gt.position, gt.block, gt.reference):
            xyz = [f"{v:.4f}" for v in p] if np.isfinite(p).all() else ["", "", ""]
            w.writerow([e, *xyz, b, int(bool(r))])


def signal_notes(reads):
    """Find the columns of a run that carry no signal, and switch off what would learn from them.

    A reader that reports no phase gives 0 (or one value) on every read, and a log without a frequency gives 0:
    a constant phase would be learned as a perfectly concentrated phase term, and a phase without a carrier
    frequency has no wavelength. Such phases are set to NaN, which the phase term skips (one carrier on every read
    is fine: each pair is on one channel anyway). Returns notes to print.
    """
    notes = []
    if not len(reads):
        return notes
    no_freq = reads.frequency <= 0
    if no_freq.all():
        notes.append(f"frequency: not given on any of the {len(reads)} reads: the phase cannot be used (no wavelength)")
    phase = reads.phase[~no_freq]
    if len(phase) and not no_freq.all() and len(np.unique(phase)) == 1:
        notes.append(f"phase: the same value ({phase[0]:.4g} rad) on every read: not a signal, the phase term is off")
        reads.phase[:] = np.nan
    elif no_freq.any():
        if not no_freq.all():
            notes.append(f"phase: {int(no_freq.sum())} reads without a frequency: their phase is not used")
        reads.phase[no_freq] = np.nan
    if len(reads) > 1 and len(np.unique(reads.rssi)) == 1:
        notes.append(f"rssi: the same value ({reads.rssi[0]:g} dBm) on every read: it carries no signal (clustering "
                     "uses the read counts; an RSSI model learns nothing from it)")
    return notes


def pose_changes(reads, min_move_m=1e-3, min_turn_rad=1e-3):
    """'none' (no read has an antenna pose), 'fixed' (every antenna keeps one pose) or 'moving'."""
    ok = np.isfinite(reads.position).all(axis=1)
    if not ok.any():
        return "none"
    for a in np.unique(reads.antenna[ok]):
        m = ok & (reads.antenna == a)
        p, q = reads.position[m], reads.quat[m]
        q = q * np.where(q[:, 3:4] < 0, -1.0, 1.0)  # q and -q are one rotation
        if np.ptp(p, axis=0).max() > min_move_m or 2 * np.arcsin(min(1.0, np.ptp(q, axis=0).max())) > min_turn_rad:
            return "moving"
    return "fixed"


def require_moving_antenna(reads, source, command):
    """Refuse (LocationError) a recording whose antenna poses never change: a detection model relative to the
    antenna, or a location from it, needs the antenna to see the tags from several places."""
    kind = pose_changes(reads)
    if kind == "moving":
        return
    what = "has no antenna poses" if kind == "none" else "has antenna poses that never change"
    raise LocationError(f"'{source}' {what} (a handheld or fixed-reader recording): {command} needs a moving "
                        "antenna with poses; `cluster` and `sweep` work on it without poses")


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
