"""Task history, inventories and schedules in one SQLite database (WAL), thesis section 4.3.4 / 4.4.2.

Tables (the `inventories` layout is fixed in docs/ARCHITECTURE.md "File formats"; the rest is ours):
- tasks(id, type, start_zone, zones [JSON list], requested_by, start [s], end [s], status, result, duration [s],
  distance [m], items, bag, updated [s], wall_start [s, UTC epoch]): one row per task, `wall_start` the wall-clock
  time at `start` (reports date the task's times by it: ROS time is sim time in a simulation), written when it
  starts and kept up to date while it runs (`updated`), so a task cut short by a crash is found at the next start
  and recorded as INTERRUPTED.
- inventories(task_id, epc, first_seen [s], x [m], y [m], yaw [rad], antenna, count, best_rssi [dBm], zone):
  one row per task and EPC, upserted as reads arrive: nothing read is lost if the process dies. The pose is the
  robot's at the first sighting (or at the first later one, when no pose was known then).
- schedules(id, weekday [0 = Monday], time ["HH:MM"], start_zone, zones [JSON list], enabled, source).
- schedule_runs(id, schedule_id, due [s], outcome [STARTED | SKIPPED], reason, task_id).
- task_zones(task_id, position, zone, selected, status, epcs [JSON list], filter [JSON]): per zone of a mission, its
  raw items (read while in the zone) and its site filter, from the mission's result; the zone's result is computed
  from them by inventory_assessment.zone_result, the rule every tool uses. (`inventories.zone` is the zone of the
  first sighting only: an item read from two zones is in both task_zones rows.)
Times are ROS time in seconds (sim time in simulation).
"""
import json
import sqlite3
import threading

from inventory_assessment import zone_result

RUNNING, SUCCEEDED, FAILED, CANCELLED, REFUSED, INTERRUPTED = (
    "RUNNING", "SUCCEEDED", "FAILED", "CANCELLED", "REFUSED", "INTERRUPTED")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS tasks (
    id INTEGER PRIMARY KEY AUTOINCREMENT, type TEXT NOT NULL, start_zone TEXT, zones TEXT, requested_by TEXT,
    start REAL, "end" REAL, status TEXT NOT NULL, result TEXT, duration REAL, distance REAL, items INTEGER,
    bag TEXT, updated REAL);
CREATE TABLE IF NOT EXISTS inventories (
    task_id INTEGER NOT NULL, epc TEXT NOT NULL, first_seen REAL, x REAL, y REAL, yaw REAL, antenna TEXT,
    count INTEGER NOT NULL, best_rssi REAL, zone TEXT, PRIMARY KEY (task_id, epc));
CREATE TABLE IF NOT EXISTS schedules (
    id INTEGER PRIMARY KEY AUTOINCREMENT, weekday INTEGER NOT NULL, time TEXT NOT NULL, start_zone TEXT,
    zones TEXT NOT NULL, enabled INTEGER NOT NULL DEFAULT 1, source TEXT);
CREATE TABLE IF NOT EXISTS schedule_runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT, schedule_id INTEGER, due REAL, outcome TEXT, reason TEXT,
    task_id INTEGER);
"""

_UPSERT = """
INSERT INTO inventories (task_id, epc, first_seen, x, y, yaw, antenna, count, best_rssi, zone)
VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)
ON CONFLICT (task_id, epc) DO UPDATE SET
    count = count + excluded.count,
    x = COALESCE(x, excluded.x), y = COALESCE(y, excluded.y), yaw = COALESCE(yaw, excluded.yaw),
    antenna = CASE WHEN excluded.best_rssi > best_rssi THEN excluded.antenna ELSE antenna END,
    best_rssi = MAX(best_rssi, excluded.best_rssi)
"""


class TaskDatabase:
    """Thread-safe access (one connection, one lock): ROS callbacks come from several threads."""

    def __init__(self, path):
        self.path = path
        self._lock = threading.Lock()
        self._db = sqlite3.connect(path, check_same_thread=False)
        self._db.row_factory = sqlite3.Row
        mode = self._db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if mode.lower() != "wal":
            raise sqlite3.OperationalError(f"{path}: cannot switch the database to WAL (got {mode}); "
                                           "put it on a local file system")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_SCHEMA)
        self._db.executescript(zone_result.SCHEMA)
        columns = [r[1] for r in self._db.execute("PRAGMA table_info(tasks)")]
        if "wall_start" not in columns:   # a database of an earlier version: its tasks have no wall-clock start
            self._db.execute("ALTER TABLE tasks ADD COLUMN wall_start REAL")

    def close(self):
        with self._lock:
            self._db.close()

    def journal_mode(self):
        with self._lock:
            return self._db.execute("PRAGMA journal_mode").fetchone()[0]

    # ---- tasks
    def recover_interrupted(self):
        """Tasks left RUNNING by a previous process are recorded INTERRUPTED with their partial data kept."""
        with self._lock, self._db:
            rows = self._db.execute("SELECT id FROM tasks WHERE status = ?", (RUNNING,)).fetchall()
            for row in rows:
                self._db.execute(
                    """UPDATE tasks SET status = ?, "end" = COALESCE(updated, start),
                       duration = COALESCE(updated, start) - start,
                       items = (SELECT COUNT(*) FROM inventories WHERE task_id = ?),
                       result = 'interrupted: the task manager stopped while the task ran (killed or restarted); '
                                || 'partial inventory kept'
                       WHERE id = ?""", (INTERRUPTED, row["id"], row["id"]))
            return [row["id"] for row in rows]

    def create_task(self, task_type, start_zone, zones, requested_by, start_s, status=RUNNING, result="",
                    wall_start_s=None):
        """`wall_start_s`: the wall-clock time (UTC epoch) at `start_s` (ROS time)."""
        with self._lock, self._db:
            cur = self._db.execute(
                "INSERT INTO tasks (type, start_zone, zones, requested_by, start, status, result, duration, distance,"
                " items, bag, updated, wall_start) VALUES (?, ?, ?, ?, ?, ?, ?, 0, 0, 0, '', ?, ?)",
                (task_type, start_zone, json.dumps(list(zones)), requested_by, start_s, status, result, start_s,
                 wall_start_s))
            return cur.lastrowid

    def touch(self, task_id, now_s, distance=None, bag=None):
        """Marks the task alive at `now_s` (the end recorded if the process dies)."""
        with self._lock, self._db:
            self._db.execute("UPDATE tasks SET updated = ?, distance = COALESCE(?, distance), bag = COALESCE(?, bag)"
                             " WHERE id = ?", (now_s, distance, bag, task_id))

    def finish_task(self, task_id, status, result, end_s, distance, items=None, bag=None):
        with self._lock, self._db:
            if items is None:
                items = self._db.execute("SELECT COUNT(*) FROM inventories WHERE task_id = ?", (task_id,)).fetchone()[0]
            self._db.execute(
                """UPDATE tasks SET status = ?, result = ?, "end" = ?, duration = ? - start, distance = ?, items = ?,
                   bag = COALESCE(?, bag), updated = ? WHERE id = ?""",
                (status, result, end_s, end_s, distance, items, bag, end_s, task_id))

    def task(self, task_id):
        with self._lock:
            row = self._db.execute("SELECT * FROM tasks WHERE id = ?", (task_id,)).fetchone()
        return _task_dict(row) if row else None

    def tasks(self, limit=100):
        with self._lock:
            rows = self._db.execute("SELECT * FROM tasks ORDER BY id DESC LIMIT ?", (limit,)).fetchall()
        return [_task_dict(r) for r in rows]

    # ---- inventories
    def add_reads(self, task_id, reads, pose, zone):
        """Upserts one batch: `reads` = [(epc, stamp_s, antenna_frame, rssi_dbm)], `pose` = (x, y, yaw) or None
        (robot pose map->base_footprint when the batch arrived; the first sighting keeps its pose)."""
        batch = {}
        for epc, stamp, antenna, rssi in reads:
            entry = batch.get(epc)
            if entry is None:
                batch[epc] = [stamp, antenna, 1, rssi]
            else:
                entry[0] = min(entry[0], stamp)
                entry[2] += 1
                if rssi > entry[3]:
                    entry[1], entry[3] = antenna, rssi
        x, y, yaw = pose if pose is not None else (None, None, None)
        rows = [(task_id, epc, e[0], x, y, yaw, e[1], e[2], e[3], zone) for epc, e in batch.items()]
        with self._lock, self._db:
            self._db.executemany(_UPSERT, rows)
        return len(rows)

    def item_count(self, task_id):
        with self._lock:
            return self._db.execute("SELECT COUNT(*) FROM inventories WHERE task_id = ?", (task_id,)).fetchone()[0]

    def inventory(self, task_id):
        with self._lock:
            rows = self._db.execute("SELECT * FROM inventories WHERE task_id = ? ORDER BY first_seen",
                                    (task_id,)).fetchall()
        return [dict(r) for r in rows]

    # ---- what each zone of a mission found (inventory_assessment.zone_result)
    def save_task_zones(self, task_id, rows):
        """`rows` = [(zone, selected, status, epcs, filter_json)] in mission order (replaces earlier rows)."""
        with self._lock, self._db:
            zone_result.save_task_zones(self._db, task_id, rows)

    def zone_results(self, task_id, references=None):
        """The ZoneResults of a task ([] when it recorded no zones)."""
        with self._lock:
            return zone_result.task_zone_results(self._db, task_id, references)

    # ---- schedules
    def replace_schedules(self, entries, source):
        """Replaces the schedules from `source` (e.g. "param") with `entries` [(weekday, "HH:MM", start_zone,
        zones)]; schedules from other sources (the interface) are kept."""
        with self._lock, self._db:
            self._db.execute("DELETE FROM schedules WHERE source = ?", (source,))
            self._db.executemany(
                "INSERT INTO schedules (weekday, time, start_zone, zones, enabled, source) VALUES (?, ?, ?, ?, 1, ?)",
                [(w, t, s, json.dumps(list(z)), source) for w, t, s, z in entries])

    def schedules(self):
        with self._lock:
            rows = self._db.execute("SELECT * FROM schedules WHERE enabled = 1 ORDER BY id").fetchall()
        return [{**dict(r), "zones": json.loads(r["zones"])} for r in rows]

    def record_schedule_run(self, schedule_id, due_s, outcome, reason, task_id=None):
        with self._lock, self._db:
            self._db.execute("INSERT INTO schedule_runs (schedule_id, due, outcome, reason, task_id) "
                             "VALUES (?, ?, ?, ?, ?)", (schedule_id, due_s, outcome, reason, task_id))

    def schedule_runs(self):
        with self._lock:
            return [dict(r) for r in self._db.execute("SELECT * FROM schedule_runs ORDER BY id").fetchall()]


def _task_dict(row):
    d = dict(row)
    d["zones"] = json.loads(d["zones"] or "[]")
    return d
