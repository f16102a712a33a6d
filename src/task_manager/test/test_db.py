"""The task database: WAL, inventory upserts, recovery of tasks cut short by a restart."""
import sqlite3

import pytest

from task_manager.db import TaskDatabase


@pytest.fixture
def db_path(tmp_path):
    return str(tmp_path / "tasks.sqlite")


def test_wal_mode_and_schema(db_path):
    db = TaskDatabase(db_path)
    assert db.journal_mode() == "wal"
    with sqlite3.connect(db_path) as other:
        cols = [r[1] for r in other.execute("PRAGMA table_info(inventories)")]
    assert cols == ["task_id", "epc", "first_seen", "x", "y", "yaw", "antenna", "count", "best_rssi", "zone"]


def test_reads_are_upserted_per_task_and_epc(db_path):
    db = TaskDatabase(db_path)
    task = db.create_task("INVENTORY", "zone_1", ["zone_1"], "ana", 100.0)
    db.add_reads(task, [("A", 101.0, "antenna_1_1", -60.0), ("A", 100.5, "antenna_1_2", -50.0),
                        ("B", 101.2, "antenna_2_1", -70.0)], (1.0, 2.0, 0.5), "zone_1")
    db.add_reads(task, [("A", 105.0, "antenna_3_1", -55.0)], (9.0, 9.0, 0.0), "zone_2")
    rows = {r["epc"]: r for r in db.inventory(task)}
    assert rows["A"]["count"] == 3 and rows["A"]["best_rssi"] == -50.0 and rows["A"]["antenna"] == "antenna_1_2"
    assert rows["A"]["first_seen"] == 100.5 and (rows["A"]["x"], rows["A"]["zone"]) == (1.0, "zone_1")
    assert rows["B"]["count"] == 1
    other = db.create_task("INVENTORY", "zone_1", ["zone_1"], "ana", 200.0)
    db.add_reads(other, [("A", 201.0, "antenna_1_1", -65.0)], None, "zone_1")
    assert db.item_count(task) == 2 and db.item_count(other) == 1
    assert db.inventory(other)[0]["x"] is None
    db.add_reads(other, [("A", 202.0, "antenna_1_1", -66.0)], (3.0, 4.0, 0.1), "zone_1")
    assert (db.inventory(other)[0]["x"], db.inventory(other)[0]["first_seen"]) == (3.0, 201.0)  # pose filled late


def test_a_running_task_is_interrupted_at_the_next_start_with_its_partial_inventory(db_path):
    db = TaskDatabase(db_path)
    task = db.create_task("INVENTORY", "zone_1", ["zone_1", "zone_3"], "ana", 100.0)
    db.add_reads(task, [("A", 101.0, "antenna_1_1", -60.0), ("B", 102.0, "antenna_1_1", -61.0)], (0, 0, 0), "z")
    db.touch(task, 130.0, distance=4.5, bag="/bags/task_00001_inventory.bag")
    done = db.create_task("DIAGNOSE", "", [], "ana", 140.0)
    db.finish_task(done, "SUCCEEDED", "ok", 141.0, 0.0)
    # the process dies here: no finish_task, connection not closed
    again = TaskDatabase(db_path)
    assert again.recover_interrupted() == [task]
    row = again.task(task)
    assert row["status"] == "INTERRUPTED" and "partial inventory kept" in row["result"]
    assert (row["end"], row["duration"], row["distance"], row["items"]) == (130.0, 30.0, 4.5, 2)
    assert row["bag"].endswith(".bag") and row["zones"] == ["zone_1", "zone_3"]
    assert again.task(done)["status"] == "SUCCEEDED"
    assert again.recover_interrupted() == []


def test_finish_task_counts_items_and_duration(db_path):
    db = TaskDatabase(db_path)
    task = db.create_task("INVENTORY", "zone_1", ["zone_1"], "ana", 10.0)
    db.add_reads(task, [("A", 11.0, "antenna_1_1", -60.0)], None, "zone_1")
    db.finish_task(task, "CANCELLED", "low battery: 15% < 20%", 25.0, 3.0)
    row = db.task(task)
    assert (row["status"], row["duration"], row["items"], row["result"]) == ("CANCELLED", 15.0, 1,
                                                                             "low battery: 15% < 20%")
    assert db.tasks()[0]["id"] == task


def test_schedules_by_source_and_runs(db_path):
    db = TaskDatabase(db_path)
    db.replace_schedules([(0, "09:00", "zone_1", ["zone_1"])], "param")
    db.replace_schedules([(0, "10:00", "zone_1", ["zone_1"])], "hri")
    db.replace_schedules([(2, "08:30", "zone_1", ["zone_1", "zone_2"])], "param")
    assert sorted((s["weekday"], s["time"]) for s in db.schedules()) == [(0, "10:00"), (2, "08:30")]
    db.record_schedule_run(1, 1000.0, "SKIPPED", "busy: task 3 (INVENTORY) is running")
    assert db.schedule_runs()[0]["reason"].startswith("busy")
