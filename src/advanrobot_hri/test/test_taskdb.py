import sqlite3

import pytest

from advanrobot_hri import taskdb
from task_manager.db import TaskDatabase


@pytest.fixture
def db_path(tmp_path):
    path = str(tmp_path / "tasks.sqlite")
    db = TaskDatabase(path)
    task_id = db.create_task("INVENTORY", "zone_1", ["zone_1", "zone_2"], "operator", 100.0)
    db.add_reads(task_id, [("E1", 101.0, "a1", -50.0), ("E2", 103.5, "a1", -60.0)], (0.0, 0.0, 0.0), "zone_1")
    db.add_reads(task_id, [("E3", 110.0, "a2", -55.0), ("E1", 111.0, "a1", -40.0)], None, "zone_2")
    db.finish_task(task_id, "SUCCEEDED", "done", 120.0, 12.5)
    db.create_task("RECOGNITION", "zone_1", ["zone_1"], "admin", 200.0)
    db.replace_schedules([(0, "08:00", "zone_1", ["zone_1"])], "param")
    db.close()
    return path


def test_tasks_newest_first_with_paging(db_path):
    reports = taskdb.TaskReports(db_path)
    rows = reports.tasks(50, 0)
    assert [r["type"] for r in rows] == ["RECOGNITION", "INVENTORY"]
    assert set(rows[0]) == set(taskdb.TASK_FIELDS) | {"started_at", "ended_at"}   # wall-clock ISO dates
    assert rows[1]["zones"] == ["zone_1", "zone_2"] and rows[1]["items"] == 3 and rows[1]["duration"] == 20.0
    assert [r["type"] for r in reports.tasks(1, 1)] == ["INVENTORY"]


def test_task_detail_has_items_by_zone_and_the_curve(db_path):
    task = taskdb.TaskReports(db_path).task(1)
    assert task["items_by_zone"] == {"zone_1": 2, "zone_2": 1}
    assert task["curve"] == [[1.0, 1], [3.5, 2], [10.0, 3]]   # Fig. 5.4: cumulative first identifications
    assert taskdb.TaskReports(db_path).task(99) is None


def test_reports_never_write_tasks(db_path):
    reports = taskdb.TaskReports(db_path)
    db = reports._read()
    with pytest.raises(sqlite3.OperationalError, match="readonly"):
        db.execute("DELETE FROM tasks")
    db.close()


def test_missing_database_gives_empty_reports(tmp_path):
    reports = taskdb.TaskReports(str(tmp_path / "none.sqlite"))
    assert reports.tasks(10, 0) == [] and reports.task(1) is None and reports.schedules() == []


def test_schedules_added_and_deleted_only_when_ours(db_path):
    reports = taskdb.TaskReports(db_path)
    row = reports.add_schedule({"weekday": 2, "time": "21:30", "zones": ["zone_2", "zone_1"]})
    assert row["source"] == "hri" and row["start_zone"] == "zone_2" and row["enabled"] is True
    assert [s["source"] for s in reports.schedules()] == ["param", "hri"]
    # task_manager reads it with its own code
    db = TaskDatabase(db_path)
    assert [s["time"] for s in db.schedules()] == ["08:00", "21:30"]
    db.close()
    with pytest.raises(taskdb.ScheduleNotOwnedError, match="~schedule"):
        reports.delete_schedule(reports.schedules()[0]["id"])
    assert reports.delete_schedule(row["id"]) is True
    assert reports.delete_schedule(row["id"]) is False


@pytest.mark.parametrize("raw, message", [
    ({"weekday": 7, "time": "08:00", "zones": ["a"]}, "weekday"),
    ({"weekday": True, "time": "08:00", "zones": ["a"]}, "weekday"),
    ({"weekday": 1, "time": "24:00", "zones": ["a"]}, "time"),
    ({"weekday": 1, "time": "08:00", "zones": []}, "zones"),
    ({"weekday": 1, "time": "08:00", "zones": ["a", "a"]}, "repeat"),
    ({"weekday": 1, "time": "08:00", "zones": ["a b"]}, "zones"),
    ({"weekday": 1, "time": "08:00", "zones": ["a"], "enabled": "yes"}, "enabled"),
])
def test_bad_schedule_names_the_field(raw, message):
    with pytest.raises(taskdb.ScheduleInputError, match=message):
        taskdb.validate_schedule(raw)
