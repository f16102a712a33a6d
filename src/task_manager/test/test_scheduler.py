"""Weekly schedule: weekday and time, on any clock (sim time starts at 1970), skipping when busy or low."""
import datetime

import pytest
from dateutil import tz as dateutil_tz

from task_manager.machine import TaskMachine
from task_manager.scheduler import ScheduleError, WeeklyScheduler, parse_entry, skip_reason

UTC = datetime.timezone.utc


def ts(*args, tz=UTC):
    return datetime.datetime(*args, tzinfo=tz).timestamp()


def entries():
    return [parse_entry({"weekday": "monday", "time": "09:00", "zones": ["zone_1", "zone_3"]}, 0),
            parse_entry({"weekday": 3, "time": "00:00", "zones": ["zone_2"], "start_zone": "zone_2"}, 1)]


def test_an_entry_is_due_once_when_its_weekday_and_time_pass():
    sched = WeeklyScheduler(entries(), UTC)
    monday = ts(2026, 12, 14, 8, 59, 59)   # 2026-12-14 is a Monday
    assert sched.due(monday - 60, monday) == []
    due = sched.due(monday, monday + 2)
    assert [(t, e.id) for t, e in due] == [(ts(2026, 12, 14, 9, 0), 0)]
    assert sched.due(monday + 2, monday + 3600) == []
    assert sched.due(monday + 3600, monday + 7 * 86400) == [(ts(2026, 12, 17), sched.entries[1])]


def test_sim_time_from_zero_is_a_thursday_in_1970():
    sched = WeeklyScheduler(entries(), UTC)
    # the harness clock starts at 1 s: 1970-01-01T00:00:01 was a Thursday, so the 00:00 Thursday entry has passed
    assert sched.due(1.0, 3600.0) == []
    assert [e.id for _, e in sched.due(1.0, 4 * 86400.0 + 9 * 3600.0)] == [0]      # Monday 5 Jan 09:00
    assert sched.next_due(1.0)[0] == 4 * 86400.0 + 9 * 3600.0


def test_time_zone_is_honoured():
    madrid = dateutil_tz.gettz("Europe/Madrid")
    sched = WeeklyScheduler(entries()[:1], madrid)
    nine_local = ts(2026, 12, 14, 9, 0, tz=madrid)
    assert nine_local == ts(2026, 12, 14, 8, 0)   # UTC+1 in winter
    assert [t for t, _ in sched.due(nine_local - 1, nine_local)] == [nine_local]


def test_clock_going_backwards_yields_nothing():
    assert WeeklyScheduler(entries(), UTC).due(ts(2026, 12, 14, 10), ts(2026, 12, 14, 8)) == []


@pytest.mark.parametrize(("raw", "expected"), [
    ({"weekday": 7, "time": "09:00", "zones": ["a"]}, r"weekday must be 0 \(Monday\) to 6"),
    ({"weekday": "funday", "time": "09:00", "zones": ["a"]}, "weekday"),
    ({"weekday": 1, "time": "9:00", "zones": ["a"]}, "time must be 'HH:MM'"),
    ({"weekday": 1, "time": "24:00", "zones": ["a"]}, "time must be 'HH:MM'"),
    ({"weekday": 1, "time": "09:00", "zones": []}, "zones must be a non-empty list"),
    ("monday", "expected a mapping"),
])
def test_bad_entries_are_refused(raw, expected):
    with pytest.raises(ScheduleError, match=expected):
        parse_entry(raw, 4)


def test_skip_when_busy_or_low_battery_or_estop():
    machine = TaskMachine(0.2)
    assert skip_reason(machine) == ""
    machine.request("TELEOP")
    machine.started(9)
    assert skip_reason(machine) == "busy: task 9 (TELEOP) is running"
    machine.finish()
    machine.on_battery(0.1)
    assert skip_reason(machine) == "low battery: 10% < 20%"
    machine.on_battery(0.9)
    machine.on_estop(True)
    assert skip_reason(machine) == "emergency stop pressed"
