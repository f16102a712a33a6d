"""Importer of one reader's log (CSV or JSON lines) into a bag and, with an items file, a ground truth.

Any reader's log has one row per read with a timestamp, an EPC, an antenna and an RSSI; phase, frequency,
reader and a pose are optional. Columns are found by the names of a preset (`generic`, `llrp` for sllurp / LLRP
tag reports, `thesis` for the Table 6.2 identifications) or mapped with `--column ROLE=NAME`. The pose of a read is
one of:
- per row, 2D (x, y, yaw) or 3D (x, y, z, qx, qy, qz, qw): the antenna's pose in the map, or with `--transforms`
  the robot's pose and the fixed robot -> antenna transforms;
- per antenna (`--antenna-poses`): fixed antennas, written as static transforms map -> antenna;
- none (a handheld reader): the bag holds the reads only, which is all that clustering needs.
The bag is what `read_run` reads (topics /rfid/reads, /tf, /tf_static), so every command works on it; the README
documents every column.
"""
from __future__ import annotations

import csv
import datetime
import json
import os
import re
from dataclasses import dataclass

import numpy as np

from .bag import BagWriter
from .csv_import import epc_of, read_transforms
from .data import GroundTruth, LocationError, number, read_csv_rows, save_ground_truth
from .transforms import quat_from_yaw

ROLES = ("timestamp", "epc", "antenna", "rssi", "phase", "frequency", "reader", "x", "y", "z", "yaw", "qx", "qy", "qz",
         "qw")
REQUIRED = ("timestamp", "epc", "antenna", "rssi")
FORMATS = ("auto", "csv", "jsonl")
TIME_UNITS = ("auto", "s", "ms", "us", "ns", "iso")
PHASE_UNITS = ("rad", "deg", "impinj")
FREQUENCY_UNITS = ("auto", "Hz", "kHz", "MHz", "channel")
POSE_MODES = ("auto", "none")
YAW_UNITS = ("rad", "deg")

_SECONDS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
_UNIT_NAMES = {"s": "seconds", "ms": "milliseconds", "us": "microseconds", "ns": "nanoseconds", "iso": "ISO 8601"}
_PHASE_RAD = {"rad": 1.0, "deg": np.pi / 180.0, "impinj": 2 * np.pi / 4096}  # Impinj RF phase angle: 0..4095

#: per role, the column names tried in order (case-insensitive), each with what it implies: a timestamp unit, an RSSI
#: scale to dBm, a phase unit or a frequency unit. sllurp's tag report dicts (sllurp/llrp.py, verb/log.py):
#: 'EPC-96' or 'EPCData' {'EPC': ...} (older) or 'EPC', 'AntennaID', 'PeakRSSI' [dBm] or 'ImpinjPeakRSSI'
#: [cdBm], 'LastSeenTimestampUTC' / 'FirstSeenTimestampUTC' [us], 'ChannelIndex' (1-based index into the hop
#: table), 'ImpinjPhase' (4096ths of a turn); `sllurp log` writes timestamp [s], reader, antenna, rssi, epc.
PRESETS = {
    "generic": {
        "timestamp": (("timestamp", {}), ("time", {}), ("stamp", {})),
        "epc": (("epc", {}), ("id", {})),
        "antenna": (("antenna", {}), ("antenna_id", {}), ("port", {})),
        "rssi": (("rssi", {}),),
        "phase": (("phase", {"phase": "rad"}),),
        "frequency": (("frequency", {}),),
    },
    "llrp": {
        "timestamp": (("LastSeenTimestampUTC", {"time": "us"}), ("FirstSeenTimestampUTC", {"time": "us"}),
                      ("timestamp", {}), ("timestamp_us", {"time": "us"})),
        "epc": (("EPC-96", {}), ("EPCData", {}), ("EPC", {}), ("epc", {})),
        "antenna": (("AntennaID", {}), ("antenna", {})),
        "rssi": (("PeakRSSI", {}), ("ImpinjPeakRSSI", {"rssi_scale": 0.01}), ("rssi", {})),
        "phase": (("ImpinjPhase", {"phase": "impinj"}), ("phase_angle", {"phase": "impinj"})),
        "frequency": (("ChannelIndex", {"frequency": "channel"}), ("channel_index", {"frequency": "channel"})),
    },
    "thesis": {
        "timestamp": (("timestamp", {"time": "us"}),),
        "epc": (("epc", {}), ("id", {})),
        "antenna": (("antenna", {}),),
        "rssi": (("rssi", {}),),
        "phase": (("phase", {"phase": "deg"}),),
        "frequency": (("frequency", {}),),
    },
}
_POSE_NAMES = {r: ((r, {}),) for r in ("reader", "x", "y", "z", "yaw", "qx", "qy", "qz", "qw")}


@dataclass
class LogOptions:
    """How to read a log; empty strings mean "the preset's" or "none"."""

    preset: str = "generic"
    fmt: str = "auto"
    columns: str = ""          # ROLE=NAME,... (overrides the preset)
    time_unit: str = ""        # one of TIME_UNITS; "": the preset's, else auto
    phase_unit: str = ""       # one of PHASE_UNITS; "": the preset's, else rad
    frequency_unit: str = "auto"
    channel_khz: str = ""      # kHz of LLRP channel index 1, 2, ...
    pose: str = "auto"
    yaw_unit: str = "rad"
    reader: str = ""           # reader name when the log has no reader column
    transforms: str = ""       # fixed transforms CSV: the log's pose is the robot's
    antenna_poses: str = ""    # CSV antenna -> fixed pose
    batch_s: float = 0.1       # reads per /rfid/reads message: those within this time

    def validate(self):
        for name, value, known in (("preset", self.preset, PRESETS), ("format", self.fmt, FORMATS),
                                   ("time-unit", self.time_unit or "auto", TIME_UNITS),
                                   ("phase-unit", self.phase_unit or "rad", PHASE_UNITS),
                                   ("frequency-unit", self.frequency_unit, FREQUENCY_UNITS),
                                   ("pose", self.pose, POSE_MODES), ("yaw-unit", self.yaw_unit, YAW_UNITS)):
            if value not in known:
                raise LocationError(f"--{name} '{value}' unknown; use one of {', '.join(known)}")
        if self.channel_khz:
            _channel_table(self.channel_khz)
        if self.transforms and self.antenna_poses:
            raise LocationError("--transforms (a moving robot) and --antenna-poses (fixed antennas) exclude each "
                                "other; give one")
        return self


# --------------------------------------------------------------------------------------------------- reading
def _load_table(path, fmt):
    """(header names as in the file, [(line, {lower-case name: text})]) of a CSV or JSON-lines log."""
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise LocationError(f"cannot read the log '{path}': {e.strerror or e}; check the path") from e
    if not raw.strip():
        raise LocationError(f"{path}: the log is empty; expected a CSV with a header row or JSON lines")
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise LocationError(f"{path}:1: UTF-16 text; save the log as UTF-8")
    if b"\x00" in raw:
        line = raw[:raw.index(b"\x00")].count(b"\n") + 1
        raise LocationError(f"{path}:{line}: a NUL byte: this is binary data, not a text log; give the CSV or "
                            "JSON-lines file")
    if fmt == "auto":
        fmt = "jsonl" if raw.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"{") else "csv"
    if fmt == "csv":
        rows = read_csv_rows(path, (), "log")
        with open(path, newline="", encoding="utf-8-sig") as f:
            header = [h.strip() for h in next(csv.reader(f))]
        return header, rows
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise LocationError(f"{path}:{line}: byte 0x{raw[e.start]:02x} is not UTF-8 text; save the log as UTF-8") \
            from e
    header, rows = [], []
    for n, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except ValueError as e:
            raise LocationError(f"{path}:{n}: not a JSON object ({e}); one tag report per line, or --format csv") \
                from None
        if not isinstance(obj, dict):
            raise LocationError(f"{path}:{n}: a JSON {type(obj).__name__}, not an object; one tag report (an object) "
                                "per line")
        row = {}
        for k, v in obj.items():
            if k not in header:
                header.append(k)
            row[str(k).strip().lower()] = _json_text(v)
        rows.append((n, row))
    return header, rows


def _json_text(v):
    """A JSON value as the text of a CSV cell; sllurp's older reports wrap values in one-element lists and put the
    EPC in {'EPC': ...}."""
    while isinstance(v, list) and len(v) == 1:
        v = v[0]
    if isinstance(v, dict):
        v = v.get("EPC", v.get("epc", ""))
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(int(v))
    return str(v).strip()


def _parse_columns(text):
    """{role: column name} of --column ROLE=NAME,..."""
    out = {}
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        role, eq, name = part.partition("=")
        role, name = role.strip().lower(), name.strip()
        if not eq or not name:
            raise LocationError(f"--column '{part}': expected ROLE=NAME, e.g. epc=EPC")
        if role not in ROLES:
            raise LocationError(f"--column '{part}': role '{role}' unknown; roles are {', '.join(ROLES)}")
        out[role] = name
    return out


def _resolve(path, header, preset, mapped):
    """{role: (lower-case column, hints)} for the roles found; refuses a mapped column that is not in the file and
    a required role without a column."""
    have = {h.lower(): h for h in header}
    found = {}
    for role, name in mapped.items():
        if name.lower() not in have:
            raise LocationError(f"{path}:1: --column {role}={name}: no column '{name}'; the log has "
                                f"{', '.join(header)}")
        hints = dict(next((h for n, h in PRESETS[preset].get(role, ()) if n.lower() == name.lower()), {}))
        found[role] = (name.lower(), hints)
    names = dict(PRESETS[preset], **_POSE_NAMES)
    for role in ROLES:
        if role in found:
            continue
        for name, hints in names.get(role, ()):
            if name.lower() in have and name.lower() not in (c for c, _h in found.values()):
                found[role] = (name.lower(), hints)
                break
    missing = [r for r in REQUIRED if r not in found]
    if missing:
        tried = "; ".join(f"{r}: {', '.join(n for n, _h in PRESETS[preset][r])}" for r in missing)
        raise LocationError(f"{path}:1: no column for {', '.join(missing)} (preset {preset} looks for {tried}); the "
                            f"log has {', '.join(header)}; map them with --column ROLE=NAME or choose --preset")
    return found


# --------------------------------------------------------------------------------------------------- stamps
_ISO = re.compile(r"^(\d{4})-(\d{2})-(\d{2})[T ](\d{2}):(\d{2})(?::(\d{2})(\.\d+)?)?\s*(Z|[+-]\d{2}:?\d{2})?$",
                  re.IGNORECASE)
_EPOCH = 1e8  # an epoch stamp in seconds of 1973 to 2286 lies in [1e8, 1e10)


def _iso_seconds(text):
    """Epoch seconds of an ISO 8601 time (a time without offset is UTC), or None when it is not one."""
    m = _ISO.match(text)
    if not m:
        return None
    y, mo, d, h, mi, sec, frac, tz = m.groups()
    try:
        t = datetime.datetime(int(y), int(mo), int(d), int(h), int(mi), int(sec or 0),
                              tzinfo=datetime.timezone.utc)
    except ValueError:
        return None
    s = (t - datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)).total_seconds() + float(frac or 0)
    if tz and tz.upper() != "Z":
        sign = -1 if tz[0] == "-" else 1
        digits = tz[1:].replace(":", "")
        s -= sign * (int(digits[:2]) * 3600 + int(digits[2:]) * 60)
    return s


def _looks(v):
    """The unit an epoch stamp `v` is in from its size ('s', 'ms', 'us', 'ns'), or None."""
    a = abs(v)
    for unit, lo in (("s", _EPOCH), ("ms", _EPOCH * 1e3), ("us", _EPOCH * 1e6), ("ns", _EPOCH * 1e9)):
        if lo <= a < lo * 1e2:
            return unit
    return None


def stamps_s(path, rows, column, unit):
    """(stamps [s], the unit used) of `column`; `unit` 'auto' detects s, ms, us, ns or ISO 8601 and refuses
    stamps that fit no unit or a mix of units; a stated unit refuses stamps that look like another one."""
    values, kinds = [], []
    for n, r in rows:
        text = r.get(column, "")
        try:
            v = float(text)
            kind = _looks(v) if np.isfinite(v) else "bad"
        except ValueError:
            v = _iso_seconds(text)
            kind = "iso" if v is not None else "bad"
        if kind == "bad":
            raise LocationError(f"{path}:{n}: column '{column}': '{text}' is neither a finite number nor an ISO 8601 "
                                "time (2017-11-17T18:45:42.382526Z); fix or delete the line")
        values.append(v)
        kinds.append(kind)
    if unit == "auto":
        seen = {}
        for (n, r), kind in zip(rows, kinds):
            if kind is None:
                raise LocationError(f"{path}:{n}: column '{column}': cannot tell the unit of '{r[column]}' (not an "
                                    "epoch time in seconds, milliseconds, microseconds or nanoseconds, e.g. a time "
                                    "since the start); give --time-unit s, ms, us or ns")
            seen.setdefault(kind, n)
        if len(seen) > 1:
            which = ", ".join(f"line {n} {_UNIT_NAMES[k]}" for k, n in sorted(seen.items(), key=lambda x: x[1]))
            raise LocationError(f"{path}: column '{column}': mixed units ({which}); convert the log to one unit")
        unit = kinds[0]
    else:
        for (n, r), kind in zip(rows, kinds):
            if kind is not None and kind != unit:
                raise LocationError(f"{path}:{n}: column '{column}': '{r[column]}' looks like {_UNIT_NAMES[kind]}, not "
                                    f"{_UNIT_NAMES[unit]} as --time-unit says; give --time-unit {kind} (or auto)")
    t = np.array(values, dtype=float) * (1.0 if unit == "iso" else _SECONDS[unit])
    bad = np.flatnonzero((t < 0) | (t >= 2.0 ** 32))
    if len(bad):
        n, r = rows[bad[0]]
        raise LocationError(f"{path}:{n}: column '{column}': '{r[column]}' is {t[bad[0]]:.6g} s, outside the ROS time "
                            "range (0 to 2^32 s); fix the line or --time-unit")
    return t, unit


# --------------------------------------------------------------------------------------------------- columns
def _frequencies_khz(path, rows, column, unit, channel_khz):
    """kHz per read (0: not given); `unit` auto tells Hz, kHz and MHz of UHF RFID carriers (860-960 MHz) apart."""
    f = np.array([number(path, n, r, column) if r.get(column, "") != "" else 0.0 for n, r in rows])
    if unit == "channel":
        if not channel_khz:
            return np.zeros(len(f)), "channel index without --channel-frequencies: frequency not known"
        table = _channel_table(channel_khz)
        idx = f.astype(np.int64)
        bad = np.flatnonzero((idx != f) | (idx < 1) | (idx > len(table)))
        if len(bad):
            n, r = rows[bad[0]]
            raise LocationError(f"{path}:{n}: column '{column}': channel index '{r[column]}' is not 1 to "
                                f"{len(table)} (--channel-frequencies has {len(table)})")
        return np.asarray(table)[idx - 1], ""
    if unit == "auto":
        given = f[f > 0]
        scale = {}
        for v in given:
            u = "MHz" if 1e2 <= v < 1e4 else "kHz" if 1e5 <= v < 1e7 else "Hz" if 1e8 <= v < 1e10 else None
            if u is None:
                k = int(np.flatnonzero(f == v)[0])
                raise LocationError(f"{path}:{rows[k][0]}: column '{column}': {v:g} is not a UHF carrier in Hz, kHz "
                                    "or MHz; give --frequency-unit (or channel with --channel-frequencies)")
            scale.setdefault(u, v)
        if len(scale) > 1:
            raise LocationError(f"{path}: column '{column}': mixed units ({', '.join(sorted(scale))}); convert the log "
                                "to one unit")
        unit = next(iter(scale), "kHz")
    khz = f * {"Hz": 1e-3, "kHz": 1.0, "MHz": 1e3}[unit]
    if (khz < 0).any() or (khz >= 2.0 ** 32).any():
        k = int(np.flatnonzero((khz < 0) | (khz >= 2.0 ** 32))[0])
        raise LocationError(f"{path}:{rows[k][0]}: column '{column}': {f[k]:g} {unit} is not a carrier frequency")
    return np.round(khz), ""


def _channel_table(text):
    try:
        table = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        table = []
    if not table or not all(np.isfinite(table)) or min(table) <= 0:
        raise LocationError(f"--channel-frequencies '{text}': expected kHz separated by commas, e.g. "
                            "865700,866300,866900,867500")
    return table


def _antenna_frames(path, rows, cols, reader_default):
    """(frame, reader, port) per read: an antenna number n becomes '<reader>.n' (or 'antenna_n' without a reader);
    an antenna id like reader-02.2 (Table 6.2) is the frame itself."""
    out = []
    for n, r in rows:
        ant = r.get(cols["antenna"], "")
        if not ant:
            raise LocationError(f"{path}:{n}: column '{cols['antenna']}' is empty; every read needs its antenna")
        reader = r.get(cols["reader"], "") if "reader" in cols else ""
        reader = reader or reader_default
        if ant.isdecimal():
            port = int(ant)
            out.append((f"{reader}.{port}" if reader else f"antenna_{port}", reader, port if port < 256 else 0))
        else:
            rd, _, port = ant.rpartition(".")
            out.append((ant, reader or rd or ant, int(port) if port.isdecimal() and int(port) < 256 else 0))
    return out


def _poses(path, rows, cols, yaw_unit):
    """(positions (n, 3), quats (n, 4), has (n,)) from the pose columns, or None when there are none."""
    if "x" not in cols and "y" not in cols:
        return None
    quat = all(k in cols for k in ("qx", "qy", "qz", "qw"))
    if "x" not in cols or "y" not in cols or not (quat or "yaw" in cols):
        have = ", ".join(k for k in ("x", "y", "z", "yaw", "qx", "qy", "qz", "qw") if k in cols)
        raise LocationError(f"{path}:1: pose columns {have}: a pose needs x, y and yaw (2D) or x, y, z, qx, qy, qz, qw "
                            "(3D); map them with --column or give --pose none")
    keys = ["x", "y"] + (["z"] if "z" in cols else []) + (["qx", "qy", "qz", "qw"] if quat else ["yaw"])
    n_rows = len(rows)
    pos, q, has = np.zeros((n_rows, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (n_rows, 1)), np.zeros(n_rows, dtype=bool)
    for i, (n, r) in enumerate(rows):
        cells = [r.get(cols[k], "") for k in keys]
        if not any(cells):
            continue  # a read without a pose: read_run interpolates it from its neighbours or skips it
        v = {k: number(path, n, r, cols[k]) for k in keys}
        pos[i] = [v["x"], v["y"], v.get("z", 0.0)]
        if quat:
            qq = np.array([v["qx"], v["qy"], v["qz"], v["qw"]])
            if abs(np.linalg.norm(qq) - 1.0) > 1e-3:
                raise LocationError(f"{path}:{n}: columns qx, qy, qz, qw are not a unit quaternion; fix or delete the "
                                    "line")
            q[i] = qq
        else:
            q[i] = quat_from_yaw(np.deg2rad(v["yaw"]) if yaw_unit == "deg" else v["yaw"])[0]
        has[i] = True
    if not has.any():
        return None
    return pos, q, has


def _antenna_pose_file(path, frames_by_port):
    """{frame: (xyz, quat)} of a CSV antenna, x, y[, z], yaw [rad] or qx..qw; the antenna is a frame or a port."""
    rows = read_csv_rows(path, ("antenna", "x", "y"), "antenna poses CSV")
    out = {}
    for n, r in rows:
        if "qw" in r:
            q = np.array([number(path, n, r, k) for k in ("qx", "qy", "qz", "qw")])
            if abs(np.linalg.norm(q) - 1.0) > 1e-3:
                raise LocationError(f"{path}:{n}: columns qx, qy, qz, qw are not a unit quaternion")
        elif "yaw" in r:
            q = quat_from_yaw(number(path, n, r, "yaw"))[0]
        else:
            raise LocationError(f"{path}:1: the antenna poses CSV needs a yaw [rad] or qx, qy, qz, qw column")
        xyz = [number(path, n, r, "x"), number(path, n, r, "y"), number(path, n, r, "z") if r.get("z") else 0.0]
        ant = r["antenna"]
        for frame in frames_by_port.get(ant, [ant]):
            out[frame] = (xyz, np.asarray(q, dtype=float))
    return out


def _items(items_path):
    """GroundTruth of an items CSV: id, x, y, z [m] (all three may be empty: position unknown), block, reference."""
    rows = read_csv_rows(items_path, ("id", "x", "y", "z"), "items CSV")
    seen, ids, pos = {}, [], []
    for n, r in rows:
        if not r["id"]:
            raise LocationError(f"{items_path}:{n}: column 'id' is empty; fix or delete the line")
        e = epc_of(r["id"])
        if e in seen:
            raise LocationError(f"{items_path}:{n}: column 'id': {r['id']} is already on line {seen[e]}")
        seen[e] = n
        ids.append(e)
        pos.append([np.nan] * 3 if not any(r[k] for k in "xyz") else [number(items_path, n, r, k) for k in "xyz"])
    return GroundTruth(np.array(ids), np.array(pos, dtype=float).reshape(-1, 3),
                       np.array([r.get("block", "") for _n, r in rows]),
                       np.array([r.get("reference", "0").lower() in ("1", "true", "yes") for _n, r in rows]))


# --------------------------------------------------------------------------------------------------- import
def import_log(log_path, bag_path, items_path="", gt_path="", options=None):
    """Convert one log into a bag (and the items into a ground truth); returns a summary dict with notes."""
    o = (options or LogOptions()).validate()
    header, rows = _load_table(log_path, o.fmt)
    cols_hints = _resolve(log_path, header, o.preset, _parse_columns(o.columns))
    cols = {role: c for role, (c, _h) in cols_hints.items()}
    hints = {}
    for _c, h in cols_hints.values():
        hints.update(h)
    notes = []
    time_unit = o.time_unit or hints.get("time", "auto")
    t, time_unit = stamps_s(log_path, rows, cols["timestamp"], time_unit)
    rssi = np.array([number(log_path, n, r, cols["rssi"], finite=False) for n, r in rows]) * hints.get("rssi_scale",
                                                                                                        1.0)
    phase_unit = o.phase_unit or hints.get("phase", "rad")
    if "phase" in cols:
        phase = np.array([number(log_path, n, r, cols["phase"], finite=False) if r.get(cols["phase"], "") != ""
                          else 0.0 for n, r in rows]) * _PHASE_RAD[phase_unit]
    else:
        phase = np.zeros(len(rows))
        notes.append("no phase column: phase 0 on every read (the phase term will be off)")
    if "frequency" in cols:
        funit = o.frequency_unit if o.frequency_unit != "auto" else \
            "channel" if o.channel_khz else hints.get("frequency", "auto")
        freq, why = _frequencies_khz(log_path, rows, cols["frequency"], funit, o.channel_khz)
        if why:
            notes.append(why)
    else:
        freq = np.zeros(len(rows))
        notes.append("no frequency column: frequency 0 (unknown) on every read")
    epcs = []
    for n, r in rows:
        e = r.get(cols["epc"], "")
        if e.lower().startswith(("b'", 'b"')) and e[-1:] in ("'", '"'):
            e = e[2:-1]  # a Python bytes repr, as a sllurp EPC printed without decoding
        if not e:
            raise LocationError(f"{log_path}:{n}: column '{cols['epc']}' is empty; every read needs its EPC")
        epcs.append(epc_of(e))
    ants = _antenna_frames(log_path, rows, cols, o.reader)
    usable = np.isfinite(rssi) & np.isfinite(phase)
    if not usable.any():
        raise LocationError(f"{log_path}: every read has a NaN or infinite rssi or phase; nothing to import")

    statics, dynamic, pose_kind = [], None, "none"
    if o.antenna_poses:
        by_port = {}
        for frame, _reader, port in ants:
            by_port.setdefault(str(port), set()).add(frame)
        fixed = _antenna_pose_file(o.antenna_poses, {k: sorted(v) for k, v in by_port.items()})
        unposed = sorted({a[0] for a in ants} - set(fixed))
        if unposed:
            raise LocationError(f"{o.antenna_poses}: no pose for the antenna {unposed[0]} of the log; it has "
                                f"{', '.join(sorted(fixed))}")
        statics = [("map", f, xyz, q) for f, (xyz, q) in sorted(fixed.items())]
        pose_kind = "fixed per antenna"
    elif o.pose != "none":
        dynamic = _poses(log_path, rows, cols, o.yaw_unit)
        if dynamic is not None:
            pose_kind = ("3D" if "qw" in cols else "2D") + (" robot pose" if o.transforms else " antenna pose")
    if o.transforms:
        if dynamic is None:
            raise LocationError(f"--transforms '{o.transforms}' needs a pose on the log's rows (x, y, yaw or x, y, z, "
                                "qx..qw): the robot's pose")
        statics, robot = read_transforms(o.transforms)
        children = {c for _p, c, _x, _q in statics}
        lacking = sorted({a[0] for a in ants} - children)
        if lacking:
            raise LocationError(f"{o.transforms}: no transform for the antenna frame {lacking[0]} of the log; it has "
                                f"{', '.join(sorted(children))}")
    if pose_kind == "none":
        notes.append("no poses: a handheld or fixed-reader recording; cluster and sweep work on it, train, locate "
                     "and evaluate refuse it")

    gt, missing, unread = None, 0, 0
    if items_path:
        gt = _items(items_path)
        known = set(gt.epc.tolist())
        tags = set(epcs)
        missing = len(tags - known)
        unread = len(known - tags)
        if missing:
            example = sorted(tags - known)[0]
            notes.append(f"{missing} of the log's {len(tags)} tags are not in the items file (e.g. {example}): they "
                         "are in the bag, and left out of the scores")
    if not os.path.isdir(os.path.dirname(os.path.abspath(bag_path))):
        raise LocationError(f"the folder of --bag '{bag_path}' does not exist; create it or give another path")

    order = [k for k in np.argsort(t, kind="stable") if usable[k]]
    with BagWriter(bag_path) as w:
        if statics:
            w.write_static(float(t.min()), statics)
        if dynamic is not None:
            pos, quat, has = dynamic
            for k in np.argsort(t, kind="stable"):
                if has[k]:
                    child = robot if o.transforms else ants[k][0]
                    w.write_tf(t[k], [("map", child, pos[k], quat[k])])
        batch, start = [], None
        for k in order:
            if start is None:
                start = t[k]
            if t[k] - start > o.batch_s and batch:
                w.write_reads(batch[-1][0], batch)
                batch, start = [], t[k]
            frame, reader, port = ants[k]
            batch.append((t[k], epcs[k], reader, port, frame, rssi[k], float(phase[k]) % (2 * np.pi),
                          int(freq[k])))
        if batch:
            w.write_reads(batch[-1][0], batch)
    if gt is not None:
        save_ground_truth(gt, gt_path)
    u = np.flatnonzero(usable)
    constant = [name for name, v in (("phase", phase[u]), ("frequency", freq[u]), ("rssi", rssi[u]))
                if name in cols and len(v) > 1 and len(np.unique(v)) == 1]
    why = {"phase": "not a signal: the phase term is off on this recording",
           "frequency": "one carrier (or none): the phase pairs need no more than one",
           "rssi": "not a signal: an RSSI model learns nothing from it"}
    for name in constant:
        notes.append(f"column {name}: the same value on every read: {why[name]}")
    return {"reads": int(usable.sum()), "skipped_nan_reads": int((~usable).sum()), "tags": len(set(epcs)),
            "antennas": sorted({a[0] for a in ants}), "time_unit": time_unit, "poses": pose_kind,
            "columns": dict(sorted(cols.items())), "constant_columns": constant,
            "items": 0 if gt is None else len(gt.epc), "tags_not_in_items": missing, "items_not_read": unread,
            "bag": bag_path, "ground_truth": gt_path or None, "notes": notes}
