"""The scheduler on sim time: a weekly entry starts an INVENTORY task; one due at the same time is skipped (busy)."""
import math

from tests.harness.plugin import wait_for

# the harness clock starts at 1 s of sim time: Thursday 1970-01-01 00:00:01 UTC; entries are set a minute or two ahead


def _schedule(minute):
    at = f"'00:{minute:02d}'"
    return (f"_schedule:=[{{weekday: thursday, time: {at}, zones: [zone_1]}},"
            f" {{weekday: 3, time: {at}, start_zone: zone_3, zones: [zone_3]}}]")


def test_scheduled_mission_starts_on_sim_time_and_a_concurrent_one_is_skipped(ros_client, sim_time, stack):
    stack.site()
    stack.fake_nav()
    stack.mission_manager()
    minute = math.ceil((sim_time.now_s + 60.0) / 60.0)   # at least 60 s of sim time (6 s wall) from now
    assert minute < 60, "the test setup took too long for a schedule within the first hour"
    stack.task_manager("task_manager", _schedule(minute))
    wait_for(lambda: len(stack.query("SELECT * FROM schedule_runs")) == 2,
             60, what="both scheduled runs decided")
    runs = stack.query("SELECT * FROM schedule_runs ORDER BY schedule_id")
    assert [r["outcome"] for r in runs] == ["STARTED", "SKIPPED"]
    task_id = runs[0]["task_id"]
    assert runs[1]["reason"] == f"busy: task {task_id} (INVENTORY) is running"
    assert runs[0]["due"] == minute * 60.0
    wait_for(lambda: stack.query("SELECT status FROM tasks WHERE id = ?", task_id)[0]["status"] != "RUNNING", 60,
             what="the scheduled mission to end")
    task = stack.query("SELECT * FROM tasks WHERE id = ?", task_id)[0]
    assert (task["status"], task["type"], task["zones"]) == ("SUCCEEDED", "INVENTORY", '["zone_1"]'), task["result"]
    assert task["requested_by"].startswith("schedule ") and task["start"] >= minute * 60.0
    assert task["items"] == 6


def test_a_schedule_row_added_while_running_starts_its_mission(ros_client, sim_time, stack):
    """The interface writes rows of `schedules` (source "hri") while the task manager runs: no restart needed."""
    import sqlite3

    stack.site()
    stack.fake_nav()
    stack.mission_manager()
    stack.task_manager("task_manager")
    assert stack.query("SELECT * FROM schedules") == []
    minute = math.ceil((sim_time.now_s + 60.0) / 60.0)
    assert minute < 60, "the test setup took too long for a schedule within the first hour"
    with sqlite3.connect(stack.db_path) as db:
        db.execute("INSERT INTO schedules (weekday, time, start_zone, zones, enabled, source) "
                   "VALUES (?, ?, ?, ?, 1, ?)", (3, f"00:{minute:02d}", "zone_1", '["zone_1"]', "hri"))
    wait_for(lambda: stack.query("SELECT * FROM schedule_runs"), 60, what="the added schedule's run")
    run = stack.query("SELECT * FROM schedule_runs")[0]
    assert (run["outcome"], run["due"]) == ("STARTED", minute * 60.0), dict(run)
    wait_for(lambda: stack.query("SELECT status FROM tasks WHERE id = ?", run["task_id"])[0]["status"] != "RUNNING",
             60, what="the scheduled mission to end")
