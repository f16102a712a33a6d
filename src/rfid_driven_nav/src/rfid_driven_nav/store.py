"""The live inventory: a durable, append-as-you-go store of first identifications.

Why SQLite in WAL mode with synchronous=FULL: every incoming TagReadArray that holds a first
identification is one committed transaction, fsynced before the next message is handled, so a
crash of the node (or of the machine) loses nothing already seen. Count and best-RSSI updates of
EPCs already stored are batched in memory and written with the next commit (at the latest every
`flush_s`): a crash can lose at most that many seconds of counts, never an EPC.

The table has the columns of the task database's `inventories` table (docs/ARCHITECTURE.md, "File
formats"), so the task manager can copy rows across unchanged; `read_inventory` is its reader.
"""
import dataclasses
import math
import os
import sqlite3
import time

FORMAT_VERSION = "1"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS inventories (
    task_id INTEGER NOT NULL,
    epc TEXT NOT NULL,
    first_seen REAL NOT NULL,   -- stamp of the first read [s]
    x REAL,                     -- robot pose in the map frame at first sight [m] (NULL: unknown)
    y REAL,                     -- [m]
    yaw REAL,                   -- [rad]
    antenna TEXT NOT NULL,      -- antenna of the first read: its tf frame, or "reader:port"
    count INTEGER NOT NULL,     -- reads of this EPC so far [reads]
    best_rssi REAL,             -- strongest read so far [dBm]
    zone TEXT NOT NULL,
    PRIMARY KEY (task_id, epc)
);
CREATE TABLE IF NOT EXISTS store_meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


class StoreError(RuntimeError):
    """The store could not be created, written or read; the message names the file."""


@dataclasses.dataclass(frozen=True)
class InventoryRow:
    """One row of `inventories` (units as in docs/ARCHITECTURE.md); unknown pose fields are NaN."""

    task_id: int
    epc: str
    first_seen: float
    x: float
    y: float
    yaw: float
    antenna: str
    count: int
    best_rssi: float
    zone: str


def _nullable(value):
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else value


def _nan(value):
    return math.nan if value is None else value


class InventoryStore:
    """Writer of one inventory's store file. `open()` does the I/O; the constructor does none."""

    def __init__(self, path, task_id=0, zone="", flush_s=1.0, clock=time.monotonic):
        self.path = os.fspath(path)
        self.task_id = task_id
        self.zone = zone
        self._flush_s = flush_s
        self._clock = clock
        self._db = None
        self._pending = {}  # epc -> [reads, best rssi] not yet written
        self._unwritten = []  # rows of a failed commit, retried with the next one
        self._last_commit = 0.0
        self.rows_written = 0

    def open(self):
        """Create (or reopen after a crash) the file; raise StoreError with a hint on failure."""
        try:
            os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
            self._db = sqlite3.connect(self.path, isolation_level=None, check_same_thread=False)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.executescript(_SCHEMA)
            self._db.execute("INSERT OR IGNORE INTO store_meta VALUES ('format_version', ?), ('created_at', ?)",
                             (FORMAT_VERSION, repr(time.time())))
        except (OSError, sqlite3.Error) as exc:
            raise StoreError(f"cannot open the inventory store {self.path}: {exc}; check that the directory "
                             f"is writable (parameter store_dir) and the disk is not full") from exc
        self._last_commit = self._clock()
        return self

    def record(self, first_sightings, reads):
        """Store one message: `first_sightings` are (read, pose) pairs, pose (x, y, yaw) or None;
        `reads` are all reads of the message (duplicates included), each with .epc and .rssi.

        The first sightings are committed (fsynced) before this returns; count / best-RSSI updates
        are committed with them or, when there is none, once `flush_s` has passed.
        """
        pending = self._pending
        for read in reads:
            entry = pending.get(read.epc)
            if entry is None:
                pending[read.epc] = [1, read.rssi]
            else:
                entry[0] += 1
                if read.rssi > entry[1]:
                    entry[1] = read.rssi
        rows = []
        for read, pose in first_sightings:
            x, y, yaw = pose if pose is not None else (None, None, None)
            entry = pending.pop(read.epc, None)
            count, best = (entry[0], entry[1]) if entry else (1, read.rssi)
            rows.append((self.task_id, read.epc, read.stamp, _nullable(x), _nullable(y), _nullable(yaw),
                         read.antenna_name, count, best, self.zone))
        if rows or self._unwritten or self._clock() - self._last_commit >= self._flush_s:
            self._commit(rows)

    def _commit(self, rows):
        rows = self._unwritten + rows
        self._unwritten = []
        try:
            self._db.execute("BEGIN IMMEDIATE")
            if rows:
                self._db.executemany("INSERT OR IGNORE INTO inventories VALUES (?,?,?,?,?,?,?,?,?,?)", rows)
            if self._pending:
                self._db.executemany(
                    "UPDATE inventories SET count = count + ?, best_rssi = MAX(COALESCE(best_rssi, ?), ?) "
                    "WHERE task_id = ? AND epc = ?",
                    [(n, best, best, self.task_id, epc) for epc, (n, best) in self._pending.items()])
            self._db.execute("COMMIT")
        except sqlite3.Error as exc:
            if self._db.in_transaction:
                self._db.execute("ROLLBACK")
            self._unwritten = rows
            raise StoreError(f"cannot write the inventory store {self.path}: {exc}; the reads stay in memory "
                             f"and are retried with the next message") from exc
        self._pending.clear()
        self.rows_written += len(rows)
        self._last_commit = self._clock()

    def flush(self):
        """Write the batched count / best-RSSI updates now."""
        if self._db is not None and self._pending:
            self._commit([])

    def close(self):
        if self._db is not None:
            self.flush()
            self._db.close()
            self._db = None


def read_inventory(path, task_id=None):
    """All rows of a store file (read-only; safe while the node writes), ordered by first_seen.

    Raises StoreError naming the file when it is missing or not a store.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise StoreError(f"inventory store {path} does not exist; ~reset answers with the path of the current one")
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            query = ("SELECT task_id, epc, first_seen, x, y, yaw, antenna, count, best_rssi, zone FROM inventories"
                     + ("" if task_id is None else " WHERE task_id = ?") + " ORDER BY first_seen, epc")
            cursor = db.execute(query, () if task_id is None else (task_id,))
            return [InventoryRow(t, e, f, _nan(x), _nan(y), _nan(w), a, c, _nan(b), z)
                    for t, e, f, x, y, w, a, c, b, z in cursor]
        finally:
            db.close()
    except sqlite3.Error as exc:
        raise StoreError(f"cannot read the inventory store {path}: {exc}") from exc
