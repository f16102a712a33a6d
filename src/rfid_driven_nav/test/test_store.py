"""The live inventory store: durable first sightings, batched counts, a reader for the task manager."""
import math
import multiprocessing
import os
import sqlite3

import pytest

from rfid_driven_nav.reads import Read
from rfid_driven_nav.store import InventoryStore, StoreError, read_inventory


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def r(epc, stamp, rssi=-60.0, frame="antenna_1_1"):
    return Read(epc, stamp, "reader_1", 1, frame, rssi)


def test_first_sightings_counts_and_best_rssi(tmp_path):
    clock = FakeClock()
    store = InventoryStore(tmp_path / "inv.sqlite", task_id=7, zone="zone_1", flush_s=1.0, clock=clock).open()
    batch = [r("A", 1.0, -70), r("A", 1.1, -50), r("B", 1.2, -65)]
    store.record([(batch[0], (1.0, 2.0, 0.5)), (batch[2], None)], batch)
    rows = {row.epc: row for row in read_inventory(tmp_path / "inv.sqlite")}
    assert rows["A"].count == 2 and rows["A"].best_rssi == -50 and rows["A"].first_seen == 1.0
    assert (rows["A"].x, rows["A"].y, rows["A"].yaw) == (1.0, 2.0, 0.5)
    assert math.isnan(rows["B"].x) and rows["B"].antenna == "antenna_1_1"
    assert rows["B"].task_id == 7 and rows["B"].zone == "zone_1"
    store.record([], [r("B", 2.0, -40)])  # batched: not written before flush_s
    assert read_inventory(tmp_path / "inv.sqlite")[1].count == 1
    clock.now = 1.5
    store.record([], [r("B", 2.5, -80)])
    b = {row.epc: row for row in read_inventory(tmp_path / "inv.sqlite")}["B"]
    assert b.count == 3 and b.best_rssi == -40
    store.close()


def _write_then_die(path, n):
    store = InventoryStore(path, flush_s=1e9).open()
    for i in range(n):
        read = Read(f"E{i:04d}", 1.0 + i, "reader_2", 3, "", -55.0)
        store.record([(read, (float(i), 0.0, 0.0))], [read, read])
    os._exit(9)  # a crash: no close(), no flush, no atexit


def test_store_survives_a_crash(tmp_path):
    path = str(tmp_path / "crash.sqlite")
    proc = multiprocessing.get_context("fork").Process(target=_write_then_die, args=(path, 50))
    proc.start()
    proc.join(30)
    assert proc.exitcode == 9
    rows = read_inventory(path)
    assert [row.epc for row in rows] == [f"E{i:04d}" for i in range(50)]
    assert rows[10].antenna == "reader_2:3" and rows[10].x == 10.0 and rows[10].count == 2
    # the node can reopen the same file after the crash and keep appending
    store = InventoryStore(path).open()
    store.record([(r("NEW", 99.0), None)], [r("NEW", 99.0)])
    store.close()
    assert len(read_inventory(path)) == 51


def test_store_is_wal_with_the_task_db_columns(tmp_path):
    path = tmp_path / "inv.sqlite"
    InventoryStore(path).open().close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    columns = [row[1] for row in db.execute("PRAGMA table_info(inventories)")]
    assert columns == ["task_id", "epc", "first_seen", "x", "y", "yaw", "antenna", "count", "best_rssi", "zone"]
    db.close()


def test_reader_errors_name_the_file(tmp_path):
    with pytest.raises(StoreError, match="missing.sqlite does not exist"):
        read_inventory(tmp_path / "missing.sqlite")
    bogus = tmp_path / "bogus.sqlite"
    bogus.write_text("not a database")
    with pytest.raises(StoreError, match="bogus.sqlite"):
        read_inventory(bogus)


def test_unwritable_directory_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(StoreError, match="store_dir"):
        InventoryStore(blocker / "inv.sqlite").open()
