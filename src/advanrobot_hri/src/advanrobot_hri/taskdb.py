"""Reports from task_manager's SQLite database (layout: task_manager/db.py, docs/ARCHITECTURE.md).

Tasks and inventories are only read (a read-only connection: `file:...?mode=ro`); the interface writes only the
`schedules` rows it owns (`source = 'hri'`), on a separate connection. task_manager owns the schema; when the
database does not exist yet the reports are empty and the schedules table is created with task_manager's layout.
"""
import json
import os
import re
import sqlite3
import threading

from inventory_assessment import store_report, zone_result

HRI_SOURCE = "hri"
_TIME = re.compile(r"^([01]\d|2[0-3]):([0-5]\d)$")
_ZONE = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
TASK_FIELDS = ("id", "type", "start_zone", "zones", "requested_by", "start", "end", "status", "result", "duration",
               "distance", "items", "wall_start")
_SCHEDULES_SCHEMA = """CREATE TABLE IF NOT EXISTS schedules (
    id INTEGER PRIMARY KEY AUTOINCREMENT, weekday INTEGER NOT NULL, time TEXT NOT NULL, start_zone TEXT,
    zones TEXT NOT NULL, enabled INTEGER NOT NULL DEFAULT 1, source TEXT)"""


class ScheduleInputError(ValueError):
    """A schedule from the page that cannot be stored; the message names the field."""


class ScheduleNotOwnedError(LookupError):
    """The schedule exists but is not the interface's (it comes from task_manager's parameters)."""


def validate_schedule(raw):
    """{"weekday": 0-6, "time": "HH:MM", "start_zone", "zones": [...], "enabled": bool} -> the same, checked."""
    weekday = raw.get("weekday")
    if isinstance(weekday, bool) or not isinstance(weekday, int) or not 0 <= weekday <= 6:
        raise ScheduleInputError(f"weekday must be 0 (Monday) to 6 (Sunday), got {weekday!r}")
    time = raw.get("time")
    if not isinstance(time, str) or not _TIME.match(time):
        raise ScheduleInputError(f"time must be 'HH:MM' (24 h), got {time!r}")
    zones = raw.get("zones")
    if not isinstance(zones, list) or not zones or not all(isinstance(z, str) and _ZONE.match(z) for z in zones):
        raise ScheduleInputError(f"zones must be a non-empty list of zone names, got {zones!r}")
    if len(set(zones)) != len(zones):
        raise ScheduleInputError(f"zones must not repeat a zone, got {zones!r}")
    start_zone = raw.get("start_zone") or zones[0]
    if not isinstance(start_zone, str) or not _ZONE.match(start_zone):
        raise ScheduleInputError(f"start_zone must be a zone name, got {start_zone!r}")
    enabled = raw.get("enabled", True)
    if not isinstance(enabled, bool):
        raise ScheduleInputError(f"enabled must be true or false, got {enabled!r}")
    return {"weekday": weekday, "time": time, "start_zone": start_zone, "zones": zones, "enabled": enabled}


class TaskReports:
    def __init__(self, path):
        self.path = path
        self._lock = threading.Lock()

    def _read(self):
        if not os.path.exists(self.path):
            return None
        db = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True, timeout=5.0)
        db.row_factory = sqlite3.Row
        return db

    def _write(self):
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        db = sqlite3.connect(self.path, timeout=5.0)
        db.row_factory = sqlite3.Row
        db.execute(_SCHEDULES_SCHEMA)
        return db

    def _query(self, sql, args=()):
        db = self._read()
        if db is None:
            return []
        try:
            return db.execute(sql, args).fetchall()
        except sqlite3.OperationalError as exc:
            if "no such table" in str(exc):
                return []
            raise
        finally:
            db.close()

    def tasks(self, limit, offset):
        rows = self._query("SELECT * FROM tasks ORDER BY id DESC LIMIT ? OFFSET ?", (limit, offset))
        return [_task(r) for r in rows]

    def task(self, task_id):
        rows = self._query("SELECT * FROM tasks WHERE id = ?", (task_id,))
        if not rows:
            return None
        task = _task(rows[0])
        task["zone_results"] = self.zone_results(task_id)
        if task["zone_results"]:
            # the zone's own items (its raw items where the site has no filter: zone_results says so)
            task["items_by_zone"] = {z["zone"]: z["items_raw"] if z["items_own"] is None else z["items_own"]
                                     for z in task["zone_results"]}
        else:   # a task recorded before task_zones existed: the zone of each item's first sighting
            zones = self._query("SELECT zone, COUNT(*) AS n FROM inventories WHERE task_id = ? GROUP BY zone "
                                "ORDER BY zone", (task_id,))
            task["items_by_zone"] = {(r["zone"] or ""): r["n"] for r in zones}
        seen = self._query("SELECT first_seen FROM inventories WHERE task_id = ? AND first_seen IS NOT NULL "
                           "ORDER BY first_seen", (task_id,))
        start = task["start"] if task["start"] is not None else (seen[0]["first_seen"] if seen else 0.0)
        # cumulative first identifications over time, as in thesis Fig. 5.4
        task["curve"] = [[round(r["first_seen"] - start, 3), i + 1] for i, r in enumerate(seen)]
        return task

    def zone_results(self, task_id):
        """What each zone of the task found (inventory_assessment.zone_result): counts, and the note when the
        site has no filter for the zone; [] when the task recorded no zones."""
        db = self._read()
        if db is None:
            return []
        try:
            results = zone_result.task_zone_results(db, task_id)
        finally:
            db.close()
        return [{**r.counts(), "note": r.note} for r in results]

    def store_report(self, task_id):
        """The task's StoreReport (inventory_assessment.store_report: items, missing, wrong zone), or None when there
        is no such task."""
        db = self._read()
        if db is None:
            return None
        try:
            return store_report.load(db, task_id)
        except sqlite3.OperationalError as exc:
            if "no such table" in str(exc):
                return None
            raise
        finally:
            db.close()

    def schedules(self):
        rows = self._query("SELECT * FROM schedules ORDER BY id")
        return [_schedule(r) for r in rows]

    def add_schedule(self, raw):
        entry = validate_schedule(raw)
        with self._lock:
            db = self._write()
            try:
                with db:
                    cur = db.execute("INSERT INTO schedules (weekday, time, start_zone, zones, enabled, source) "
                                     "VALUES (?, ?, ?, ?, ?, ?)",
                                     (entry["weekday"], entry["time"], entry["start_zone"], json.dumps(entry["zones"]),
                                      int(entry["enabled"]), HRI_SOURCE))
                row = db.execute("SELECT * FROM schedules WHERE id = ?", (cur.lastrowid,)).fetchone()
            finally:
                db.close()
        return _schedule(row)

    def delete_schedule(self, schedule_id):
        """True when deleted; False when there is no such schedule; ScheduleNotOwnedError for task_manager's own."""
        with self._lock:
            db = self._write()
            try:
                row = db.execute("SELECT source FROM schedules WHERE id = ?", (schedule_id,)).fetchone()
                if row is None:
                    return False
                if row["source"] != HRI_SOURCE:
                    raise ScheduleNotOwnedError(f"schedule {schedule_id} comes from task_manager's ~schedule parameter "
                                           f"(source {row['source']!r}); change it there")
                with db:
                    db.execute("DELETE FROM schedules WHERE id = ?", (schedule_id,))
            finally:
                db.close()
        return True


def _task(row):
    d = dict(row)
    out = {name: d.get(name) for name in TASK_FIELDS}
    # wall-clock dates (ROS time is sim time in a simulation): the task's start and end as ISO 8601 UTC
    out["started_at"] = store_report.iso_date(d, d.get("start")) or None
    out["ended_at"] = store_report.iso_date(d, d.get("end")) or None
    try:
        out["zones"] = json.loads(d.get("zones") or "[]")
    except ValueError:
        out["zones"] = []
    return out


def _schedule(row):
    d = dict(row)
    try:
        zones = json.loads(d["zones"])
    except (TypeError, ValueError):
        zones = []
    return {"id": d["id"], "weekday": d["weekday"], "time": d["time"], "start_zone": d["start_zone"],
            "zones": zones, "enabled": bool(d["enabled"]), "source": d["source"]}
