"""Readers of the inventory data sets of §5.1.1 (R, H, P, Z and the manual verification).

Every reader takes an IssueLog and records there each row or file it cannot use, naming the file, the
line (the header is line 1) and the column; the rest of the file is still read. Files are never
changed. Column names are matched case-insensitively, with the aliases listed in each reader.
"""
from __future__ import annotations

import csv
import math
import os
import sqlite3
from collections import defaultdict
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Optional

from inventory_assessment import zone_result
from inventory_assessment.epc import decode_epc, normalise_epc, normalise_sku
from inventory_assessment.issues import KEPT, LEFT_OUT, InputError, Issue
from inventory_assessment.measures import aisles_length

ROBOT = "robot"
HANDHELD = "handheld"

EPC_ALIASES = ("epc", "epc_hex", "tag", "tag_id", "tagid", "epc id", "epc_id")
TIME_ALIASES = ("timestamp", "time", "stamp", "first_seen", "t", "date", "datetime")
ZONE_ALIASES = ("zone", "zone_name", "area")
SKU_ALIASES = ("sku", "gtin", "reference", "product", "item_reference", "ean")
QTY_ALIASES = ("quantity", "qty", "count", "stock", "units", "on_hand")
ROUND_ALIASES = ("round", "pass", "run", "inventory")


@dataclass
class Round:
    """One inventory round I_i of one device in one zone (§5.1.1: R_i or H_i)."""

    device: str                                   # ROBOT or HANDHELD
    name: str                                     # label, e.g. "task12" or a file stem
    zone: str                                     # zone inventoried; "" when unknown
    first_seen: dict = field(default_factory=dict)  # EPC -> first read stamp [s] (None when unknown)
    start_s: Optional[float] = None                  # start of the round, same clock as first_seen [s]
    duration_s: Optional[float] = None               # Δt [s]
    distance_m: Optional[float] = None               # travelled distance [m]
    source: str = ""

    @property
    def epcs(self):
        return set(self.first_seen)

    @property
    def key(self):
        return (self.device, self.name, self.zone)

    def effective_duration(self):
        """Δt: given, else the span of the read stamps from the start (or the first read)."""
        if self.duration_s is not None:
            return self.duration_s
        stamps = [t for t in self.first_seen.values() if t is not None]
        if not stamps:
            return None
        start = self.start_s if self.start_s is not None else min(stamps)
        return max(stamps) - start


@dataclass
class Perpetual:
    quantities: dict   # SKU -> quantity (P_1..n)


@dataclass
class Layout:
    area_m2: Optional[float]
    aisles_length_m: Optional[float]  # eq. 5.9: sum of the aisles of the zone
    n_aisles: int = 0


# ------------------------------------------------------------------------------------ generic table
def read_table(path, log):
    """(header, rows) of a CSV/TSV/semicolon file; header lower-cased and stripped, rows as
    (line number, cells). A missing or unreadable file raises InputError."""
    if os.path.isdir(path):
        raise InputError(Issue(str(path), None, None, "is a folder; give a CSV file"))
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            text = f.read()
    except OSError as exc:
        raise InputError(Issue(str(path), None, None, f"cannot read the file ({exc.strerror or exc}); check the "
                               "path")) from exc
    except UnicodeDecodeError as exc:
        with open(path, "rb") as f:
            line = f.read(exc.start).count(b"\n") + 1
        raise InputError(Issue(str(path), line, None, f"byte 0x{exc.object[exc.start]:02x} is not UTF-8 text; save "
                               "the file as UTF-8 CSV")) from exc
    if "\x00" in text:
        raise InputError(Issue(str(path), text[:text.index("\x00")].count("\n") + 1, None,
                               "a NUL byte: this is not a text CSV file; export it as CSV"))
    first = text.splitlines()[0] if text.strip() else ""
    delimiter = max((",", ";", "\t"), key=first.count) if first else ","
    try:
        lines = list(csv.reader(text.splitlines(), delimiter=delimiter))
    except csv.Error as exc:
        raise InputError(Issue(str(path), None, None, f"not a CSV file ({exc}); export it as CSV")) from exc
    if not lines:
        return [], []
    header = [h.strip().lower() for h in lines[0]]
    rows = [(n, [c.strip() for c in cells]) for n, cells in enumerate(lines[1:], start=2)
            if any(c.strip() for c in cells)]
    return header, rows


def find_column(header, aliases):
    for a in aliases:
        if a in header:
            return header.index(a)
    return None


def _cell(cells, idx):
    return cells[idx] if idx is not None and idx < len(cells) else ""


#: epoch stamps above this many seconds (year 5138) are milliseconds or microseconds given where seconds are expected
MAX_EPOCH_S = 1e11


def parse_time(text):
    """Seconds from a number [s] or an ISO 8601 date-time (naive = UTC); None when empty; ValueError else (also
    for NaN, infinity, and numbers too large to be epoch seconds: milliseconds or microseconds)."""
    t = text.strip()
    if not t:
        return None
    try:
        v = float(t)
    except ValueError:
        v = None
    if v is not None:
        if not math.isfinite(v):
            raise ValueError(f"'{t}' is not a finite number")
        if abs(v) >= MAX_EPOCH_S:
            unit = "microseconds" if abs(v) >= 1e14 else "milliseconds"
            raise ValueError(f"'{t}' looks like epoch {unit}, not seconds; convert the column to seconds")
        return v
    try:
        dt = datetime.fromisoformat(t.replace("Z", "+00:00"))
        if dt.tzinfo is None:
            dt = dt.replace(tzinfo=timezone.utc)
        return dt.timestamp()
    except OverflowError as exc:  # e.g. year 1 with a negative offset
        raise ValueError(f"'{t}' is out of the range of dates") from exc


def parse_number(text):
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(text)
    return v


# ------------------------------------------------------------------------------------ EPC lists
def read_epc_csv(path, device, log, zone="", name=None):
    """A CSV of EPCs (handheld export, or a robot inventory exported as CSV): one round per file, or per
    value of a `round` column, and per value of a `zone` column when there is one (else `zone`).

    Columns: epc (aliases: epc_hex, tag, tag_id), optional timestamp (s or ISO 8601; the first read of
    an EPC counts), optional zone, optional round. A file whose first line is already an EPC is read as
    a headerless list of EPCs. A file with no EPC column is left out (InputError).
    """
    header, rows = read_table(path, log)
    stem = name or os.path.splitext(os.path.basename(str(path)))[0]
    epc_col = find_column(header, EPC_ALIASES)
    if epc_col is None:
        if header and normalise_epc(header[0]) and len(header[0]) >= 8:
            rows = [(1, [h.upper() for h in header]), *rows]
            header, epc_col = [], 0
        else:
            raise InputError(Issue(str(path), 1, None,
                                   f"no EPC column: expected one of {', '.join(EPC_ALIASES)}; found columns "
                                   f"{', '.join(header) or '(none)'}. Rename the EPC column to 'epc'"))
    time_col, zone_col, round_col = (find_column(header, a) for a in (TIME_ALIASES, ZONE_ALIASES, ROUND_ALIASES))
    epc_name = header[epc_col] if header else "1"
    rounds = {}
    seen_line = {}
    for line, cells in rows:
        raw = _cell(cells, epc_col)
        epc = normalise_epc(raw)
        if epc is None:
            log.add(path, line, epc_name, f"'{raw}' is not a hexadecimal EPC")
            continue
        stamp = None
        if time_col is not None:
            try:
                stamp = parse_time(_cell(cells, time_col))
            except ValueError as exc:
                if "looks like" in str(exc):  # a whole column in the wrong unit: every stamp would be wrong
                    raise InputError(Issue(str(path), line, header[time_col], str(exc))) from exc
                why = str(exc) if "finite" in str(exc) else \
                    f"'{_cell(cells, time_col)}' is not a time (seconds or ISO 8601)"
                log.add(path, line, header[time_col], f"{why}; the EPC is kept without a stamp", KEPT)
        z = _cell(cells, zone_col) or zone
        rnd = _cell(cells, round_col) or stem
        label = rnd if round_col is not None else stem
        r = rounds.setdefault((label, z), Round(device, label, z, source=str(path)))
        key = (label, z, epc)
        if epc in r.first_seen:
            log.add(path, line, epc_name, f"duplicate row: EPC {epc} already on line {seen_line[key]}; "
                    "counted once, earliest stamp kept", KEPT)
            old = r.first_seen[epc]
            if stamp is not None and (old is None or stamp < old):
                r.first_seen[epc] = stamp
            continue
        seen_line[key] = line
        r.first_seen[epc] = stamp
    return list(rounds.values())


# ------------------------------------------------------------------------------------ P, Z, layout
def read_perpetual_csv(path, log, known_skus=None):
    """The perpetual inventory P_1..n: columns sku (aliases gtin, reference, ean) and quantity (qty,
    count, stock). Quantities must be whole numbers ≥ 0. A duplicate SKU keeps its first line. With
    `known_skus` (the union of the zone file), an SKU not listed there is reported and left out."""
    header, rows = read_table(path, log)
    sku_col, qty_col = find_column(header, SKU_ALIASES), find_column(header, QTY_ALIASES)
    for col, what, aliases in ((sku_col, "SKU", SKU_ALIASES), (qty_col, "quantity", QTY_ALIASES)):
        if col is None:
            raise InputError(Issue(str(path), 1, None, f"no {what} column: expected one of {', '.join(aliases)}; "
                                   f"found {', '.join(header) or '(none)'}"))
    quantities, first_line = {}, {}
    for line, cells in rows:
        raw_sku, raw_q = _cell(cells, sku_col), _cell(cells, qty_col)
        if not raw_sku:
            log.add(path, line, header[sku_col], "empty SKU")
            continue
        sku = normalise_sku(raw_sku)
        try:
            q = parse_number(raw_q)
            if q < 0 or q != int(q):
                raise ValueError(raw_q)
        except ValueError:
            log.add(path, line, header[qty_col], f"quantity '{raw_q}' of SKU {raw_sku} is not a whole number ≥ 0")
            continue
        if sku in quantities:
            log.add(path, line, header[sku_col], f"duplicate SKU {raw_sku} (first on line {first_line[sku]}, "
                    f"quantity {quantities[sku]}); this line (quantity {int(q)}) is left out")
            continue
        if known_skus is not None and sku not in known_skus:
            log.add(path, line, header[sku_col], f"unknown SKU {raw_sku}: in no zone of the zones file; add it "
                    "there to count it")
            continue
        quantities[sku] = int(q)
        first_line[sku] = line
    return Perpetual(quantities)


def read_zones_csv(path, log):
    """Z = {Z_1..Z_n}: product types of each zone, columns zone and sku, one row per pair."""
    header, rows = read_table(path, log)
    zone_col, sku_col = find_column(header, ZONE_ALIASES), find_column(header, SKU_ALIASES)
    if zone_col is None or sku_col is None:
        raise InputError(Issue(str(path), 1, None, "expected columns 'zone' and 'sku'; found "
                               f"{', '.join(header) or '(none)'}"))
    zones, first_line = defaultdict(set), {}
    for line, cells in rows:
        z, raw = _cell(cells, zone_col), _cell(cells, sku_col)
        if not z or not raw:
            log.add(path, line, header[zone_col] if not z else header[sku_col], "empty zone or SKU")
            continue
        sku = normalise_sku(raw)
        if (z, sku) in first_line:
            log.add(path, line, header[sku_col], f"duplicate row: zone {z}, SKU {raw} already on line "
                    f"{first_line[(z, sku)]}; counted once", KEPT)
            continue
        first_line[(z, sku)] = line
        zones[z].add(sku)
    return dict(zones)


def read_layout_csv(path, log):
    """Layout per zone: columns zone, area_m2 and aisle_length_m (or aisles_length_m). Several rows of
    a zone are its aisles, summed (eq. 5.9); the area may be given on any one of them."""
    header, rows = read_table(path, log)
    zone_col = find_column(header, ZONE_ALIASES)
    area_col = find_column(header, ("area_m2", "area", "a"))
    len_col = find_column(header, ("aisles_length_m", "aisle_length_m", "length_m", "l_aisles", "length"))
    if zone_col is None or (area_col is None and len_col is None):
        raise InputError(Issue(str(path), 1, None, "expected columns zone, area_m2, aisle_length_m; found "
                               f"{', '.join(header) or '(none)'}"))
    areas, lengths = {}, defaultdict(list)
    for line, cells in rows:
        z = _cell(cells, zone_col)
        for col, target in ((area_col, "area"), (len_col, "length")):
            raw = _cell(cells, col)
            if col is None or not raw:
                continue
            try:
                v = parse_number(raw)
                if v <= 0:
                    raise ValueError(raw)
            except ValueError:
                log.add(path, line, header[col], f"'{raw}' is not a positive number")
                continue
            if target == "length":
                lengths[z].append(v)
            elif z in areas and areas[z] != v:
                log.add(path, line, header[col], f"zone {z} has area {areas[z]} m² already; {v} left out")
            else:
                areas[z] = v
    return {z: Layout(areas.get(z), aisles_length(lengths[z]) if lengths.get(z) else None, len(lengths.get(z, [])))
            for z in set(areas) | set(lengths)}


# ------------------------------------------------------------------------------------ verification
TRUE_WORDS = {"1", "yes", "y", "true", "t", "x", "found", "readable", "si", "sí"}
FALSE_WORDS = {"0", "no", "n", "false", "f", "", "-"}


def _bool(text):
    t = text.strip().lower()
    if t in TRUE_WORDS:
        return True
    if t in FALSE_WORDS:
        return False
    raise ValueError(text)


def read_verification_csv(path, log, sku_zones):
    """Manual verification of the alleged misses (eq. 5.6). One row per item searched for, as in the
    alleged-misses list the report writes: columns sku (or epc), found, readable (yes/no, 1/0), optional
    epc (read with the handheld at verification), zone and quantity (default 1).

    Returns {zone: {sku: [epc or None, ...]}} of the items found AND readable. `sku_zones` maps a SKU to
    its zones; an SKU in none is reported as unknown.
    """
    header, rows = read_table(path, log)
    sku_col, epc_col = find_column(header, SKU_ALIASES), find_column(header, EPC_ALIASES)
    found_col, read_col = find_column(header, ("found",)), find_column(header, ("readable", "detectable"))
    zone_col, qty_col = find_column(header, ZONE_ALIASES), find_column(header, ("quantity", "qty", "count", "n_found"))
    if (sku_col is None and epc_col is None) or found_col is None or read_col is None:
        raise InputError(Issue(str(path), 1, None, "expected columns sku (or epc), found and readable; found "
                               f"{', '.join(header) or '(none)'}"))
    out = defaultdict(lambda: defaultdict(list))
    for line, cells in rows:
        epc = normalise_epc(_cell(cells, epc_col)) if _cell(cells, epc_col) else None
        if epc_col is not None and _cell(cells, epc_col) and epc is None:
            log.add(path, line, header[epc_col], f"'{_cell(cells, epc_col)}' is not a hexadecimal EPC; the row is "
                    "used without it", KEPT)
        raw_sku = _cell(cells, sku_col)
        sku = normalise_sku(raw_sku) if raw_sku else (decode_epc(epc).sku if epc else "")
        if not sku:
            log.add(path, line, header[sku_col] if sku_col is not None else header[epc_col], "no SKU nor EPC")
            continue
        try:
            found, readable = _bool(_cell(cells, found_col)), _bool(_cell(cells, read_col))
        except ValueError:
            bad = found_col if _cell(cells, found_col).lower() not in TRUE_WORDS | FALSE_WORDS else read_col
            log.add(path, line, header[bad], f"'{_cell(cells, bad)}' is not yes/no (or 1/0)")
            continue
        qty = 1
        if qty_col is not None and _cell(cells, qty_col):
            try:
                qty = int(parse_number(_cell(cells, qty_col)))
                if qty < 0 or qty != parse_number(_cell(cells, qty_col)):
                    raise ValueError
            except ValueError:
                log.add(path, line, header[qty_col], f"quantity '{_cell(cells, qty_col)}' is not a whole number ≥ 0")
                continue
        zones = sku_zones.get(sku, set())
        z = _cell(cells, zone_col)
        if not zones:
            log.add(path, line, header[sku_col] if sku_col is not None else header[epc_col],
                    f"unknown SKU {raw_sku or sku}: in no zone of the zones file")
            continue
        if not z:
            if len(zones) > 1:
                log.add(path, line, header[sku_col] if sku_col is not None else header[epc_col],
                        f"SKU {sku} belongs to zones {', '.join(sorted(zones))}: add a 'zone' column")
                continue
            z = next(iter(zones))
        elif z not in zones:
            log.add(path, line, header[zone_col], f"SKU {sku} is not a product type of zone {z}")
            continue
        if found and readable:
            out[z][sku].extend([epc] if qty == 1 else [None] * qty)
    return {z: dict(v) for z, v in out.items()}


# ------------------------------------------------------------------------------------ rounds metadata
def read_rounds_csv(path, log):
    """Durations and distances of rounds that their source does not give (handheld exports without
    stamps, robot CSVs): columns device, round, optional zone, duration_s, distance_m, start_s.
    Returns {(device, round, zone): {field: value}} (zone "" matches every zone of the round)."""
    header, rows = read_table(path, log)
    cols = {k: find_column(header, a) for k, a in (("device", ("device",)), ("round", (*ROUND_ALIASES, "name")),
                                                     ("zone", ZONE_ALIASES), ("duration_s", ("duration_s", "duration")),
                                                     ("distance_m", ("distance_m", "distance")),
                                                     ("start_s", ("start_s", "start")))}
    if cols["device"] is None or cols["round"] is None:
        raise InputError(Issue(str(path), 1, None, "expected columns device, round, duration_s, distance_m; found "
                               f"{', '.join(header) or '(none)'}"))
    out = {}
    for line, cells in rows:
        device = _cell(cells, cols["device"]).lower()
        if device not in (ROBOT, HANDHELD):
            log.add(path, line, header[cols["device"]], f"device '{device}' is neither robot nor handheld")
            continue
        values = {}
        for k in ("duration_s", "distance_m", "start_s"):
            raw = _cell(cells, cols[k])
            if cols[k] is None or not raw:
                continue
            try:
                values[k] = parse_time(raw) if k == "start_s" else parse_number(raw)
            except ValueError:
                log.add(path, line, header[cols[k]], f"'{raw}' is not a number")
        out[(device, _cell(cells, cols["round"]), _cell(cells, cols["zone"]))] = values
    return out


def apply_rounds_metadata(rounds, metadata):
    for r in rounds:
        for key in ((r.device, r.name, r.zone), (r.device, r.name, "")):
            for k, v in metadata.get(key, {}).items():
                setattr(r, k, v)


# ------------------------------------------------------------------------------------ ground truth
def read_ground_truth(path, log):
    """Ground truth (simulation): a CSV of epc, zone, x, y, z (zone, x, y, z optional), or a plain list of
    EPCs. Returns {EPC: zone}."""
    header, rows = read_table(path, log)
    epc_col = find_column(header, EPC_ALIASES)
    if epc_col is None and header and normalise_epc(header[0]):
        rows, header, epc_col = [(1, header), *rows], [], 0
    if epc_col is None:
        raise InputError(Issue(str(path), 1, None, f"no EPC column; found {', '.join(header) or '(none)'}"))
    zone_col = find_column(header, ZONE_ALIASES)
    out = {}
    for line, cells in rows:
        epc = normalise_epc(_cell(cells, epc_col))
        if epc is None:
            log.add(path, line, header[epc_col] if header else "1", f"'{_cell(cells, epc_col)}' is not an EPC")
            continue
        if epc in out:
            log.add(path, line, header[epc_col] if header else "1", f"duplicate EPC {epc}; counted once", KEPT)
            continue
        out[epc] = _cell(cells, zone_col)
    return out


# ------------------------------------------------------------------------------------ task database
def _task_times(value):
    if value is None:
        return None
    if isinstance(value, (int, float)):
        return float(value)
    try:
        return parse_time(str(value))
    except ValueError:
        return None


def read_task_db(path, log, task_ids=None):
    """Robot rounds from the task database (docs/ARCHITECTURE.md "File formats"): table inventories
    (task_id, epc, first_seen, x, y, yaw, antenna, count, best_rssi, zone), one round per task and zone;
    duration, distance and start from table tasks when it has them (extra columns are ignored)."""
    if not os.path.exists(path):
        raise InputError(Issue(str(path), None, None, "no such task database; check the path"))
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        cols = [r[1] for r in con.execute("PRAGMA table_info(inventories)")]
        if not cols:
            raise InputError(Issue(str(path), None, "inventories", "the database has no table 'inventories'"))
        missing = {"task_id", "epc"} - set(cols)
        if missing:
            raise InputError(Issue(str(path), None, ", ".join(sorted(missing)),
                                   "table inventories lacks these columns"))
        sel = ["task_id", "epc"] + [c for c in ("first_seen", "zone") if c in cols]
        query = f"SELECT {', '.join(sel)} FROM inventories"  # column names come from PRAGMA
        params = ()
        if task_ids:
            query += f" WHERE task_id IN ({', '.join('?' * len(task_ids))})"
            params = tuple(task_ids)
        rounds = {}
        for rowid, row in enumerate(con.execute(query + " ORDER BY rowid", params), start=1):
            rec = dict(zip(sel, row))
            epc = normalise_epc(rec["epc"] or "")
            if epc is None:
                log.add(f"{path}#inventories", rowid, "epc", f"'{rec['epc']}' is not a hexadecimal EPC")
                continue
            zone = rec.get("zone") or ""
            r = rounds.setdefault((rec["task_id"], zone), Round(ROBOT, f"task{rec['task_id']}", zone, source=str(path)))
            t = rec.get("first_seen")
            if epc in r.first_seen:
                log.add(f"{path}#inventories", rowid, "epc", f"duplicate row of task {rec['task_id']} EPC {epc}; "
                        "counted once", KEPT)
                if t is not None and (r.first_seen[epc] is None or t < r.first_seen[epc]):
                    r.first_seen[epc] = t
                continue
            r.first_seen[epc] = t
        rounds = _zone_rounds(con, rounds, path)
        tcols = [r[1] for r in con.execute("PRAGMA table_info(tasks)")]
        if "id" in tcols:
            want = [c for c in ("start", "duration", "distance") if c in tcols]
            if want:
                info = {row[0]: dict(zip(want, row[1:]))
                        for row in con.execute(f"SELECT id, {', '.join(want)} FROM tasks")}
                per_task = defaultdict(list)
                for (tid, _zone), r in rounds.items():
                    per_task[tid].append(r)
                for tid, rs in per_task.items():
                    meta = info.get(tid, {})
                    for r in rs:
                        r.start_s = _task_times(meta.get("start"))
                        if len(rs) == 1:  # a task's duration and distance are a zone's only when it had one zone
                            r.duration_s = _task_times(meta.get("duration"))
                            r.distance_m = _task_times(meta.get("distance"))
    except sqlite3.Error as exc:
        raise InputError(Issue(str(path), None, None, f"cannot read the task database ({exc})")) from exc
    finally:
        con.close()
    return list(rounds.values())


def _zone_rounds(con, rounds, path):
    """The rounds of tasks that recorded their zones (task_zones, inventory_assessment.zone_result): one per
    inventoried zone holding the items read while in it (raw R_z, an item read from two zones in both), rather than
    one per zone of the items' first sightings. Tasks without task_zones keep their first-sighting rounds."""
    by_task = defaultdict(dict)
    for (tid, zone), r in rounds.items():
        by_task[tid][zone] = r
    out = {}
    for tid, zones in by_task.items():
        recorded = zone_result.load_task_zones(con, tid)
        if not recorded:
            out.update({(tid, z): r for z, r in zones.items()})
            continue
        first = {}
        for r in zones.values():
            first.update(r.first_seen)
        for z in recorded:
            if z.selected:
                out[(tid, z.zone)] = Round(ROBOT, f"task{tid}", z.zone, source=str(path),
                                           first_seen={e: first.get(e) for e in sorted(z.raw)})
    return out


# ------------------------------------------------------------------------------------ bags
def tag_read_typestore():
    """A rosbags typestore (ROS 1 Noetic) with this version's advanrobot_msgs/TagRead and TagReadArray (to write
    bags in tests and tools); bags are READ with their own definitions (read_bag)."""
    from inventory_assessment.msgdefs import expected_typestore  # imported here: rosbags is slow, only bags need it

    return expected_typestore()


def read_bag(path, log, zone="", topic="/rfid/reads"):
    """One robot round from a ROS 1 bag's /rfid/reads (advanrobot_msgs/TagReadArray): each EPC's
    earliest read stamp; Δt from the bag's first to last message. Decoded with the definitions stored in the
    bag (msgdefs.bag_typestore): another TagRead layout is read when it has stamp and epc, else refused."""
    from rosbags.rosbag1 import Reader, ReaderError

    from inventory_assessment import msgdefs

    if os.path.isdir(path):
        raise InputError(Issue(str(path), None, None, "is a folder, not a bag; give the .bag file"))
    if not os.path.isfile(path):
        raise InputError(Issue(str(path), None, None, "no such bag; check the path"))
    stem = os.path.splitext(os.path.basename(str(path)))[0]
    r = Round(ROBOT, stem, zone, source=str(path))
    conns = []
    try:
        with Reader(path) as bag:
            conns = [c for c in bag.connections if c.topic == topic]
            if not conns:
                raise InputError(Issue(str(path), None, topic, f"the bag has no topic {topic}; topics: "
                                       f"{', '.join(sorted({c.topic for c in bag.connections})) or 'none'}"))
            try:
                store, notes = msgdefs.bag_typestore(conns, msgdefs.REQUIRED_FIELDS)
            except msgdefs.DefinitionError as exc:
                raise InputError(Issue(str(path), None, topic, str(exc))) from exc
            for note in notes:
                log.add(path, None, topic, note, KEPT)
            r.start_s, end = bag.start_time * 1e-9, bag.end_time * 1e-9
            r.duration_s = end - r.start_s
            for conn, _t, raw in bag.messages(connections=conns):
                msg = store.deserialize_ros1(raw, conn.msgtype)
                for read in msg.reads:
                    epc = normalise_epc(read.epc) if isinstance(read.epc, str) else None
                    if epc is None:
                        log.add(path, None, "reads.epc", f"'{read.epc}' is not a hexadecimal EPC")
                        continue
                    t = read.stamp.sec + read.stamp.nanosec * 1e-9
                    if epc not in r.first_seen or t < r.first_seen[epc]:
                        r.first_seen[epc] = t
    except ReaderError as exc:
        raise InputError(Issue(str(path), None, None, f"not a readable ROS 1 bag ({exc}); re-record it or run "
                               "`rosbag reindex` on a copy")) from exc
    except (KeyError, ValueError, IndexError, AssertionError, AttributeError, TypeError, UnicodeDecodeError) as exc:
        if isinstance(exc, InputError):
            raise
        digests = ", ".join(sorted({f"{c.msgtype.replace('/msg/', '/')} md5 {c.digest}" for c in conns}))
        raise InputError(Issue(str(path), None, topic, f"a message could not be decoded ({type(exc).__name__}) with "
                               f"the definitions stored in the bag ({digests}); the bag may be truncated")) from exc
    return [r]


__all__ = ["HANDHELD", "LEFT_OUT", "ROBOT", "Layout", "Perpetual", "Round", "apply_rounds_metadata", "read_bag",
           "read_epc_csv", "read_ground_truth", "read_layout_csv", "read_perpetual_csv", "read_rounds_csv",
           "read_task_db", "read_verification_csv", "read_zones_csv", "tag_read_typestore"]
