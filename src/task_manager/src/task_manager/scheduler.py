"""Weekly schedule of zone missions (thesis section 4.3.4): which INVENTORY tasks fall due between two clock
readings. The clock is passed in (ROS time, so sim time works); dates are in the configured time zone."""
import dataclasses
import datetime
import re

_TIME = re.compile(r"^([01]\d|2[0-3]):([0-5]\d)$")
WEEKDAYS = ("monday", "tuesday", "wednesday", "thursday", "friday", "saturday", "sunday")


class ScheduleError(ValueError):
    """A schedule entry that cannot be used; the message names the entry and the field."""


@dataclasses.dataclass(frozen=True)
class ScheduleEntry:
    id: int
    weekday: int          # 0 = Monday ... 6 = Sunday
    time: str             # "HH:MM", local time of the configured zone
    start_zone: str
    zones: tuple

    @property
    def minutes(self):
        hours, minutes = self.time.split(":")
        return int(hours) * 60 + int(minutes)


def parse_entry(raw, index, entry_id=None):
    """One entry from a parameter or the database: {weekday: 0-6 or "monday", time: "HH:MM", zones, start_zone}."""
    where = f"schedule[{index}]"
    if not isinstance(raw, dict):
        raise ScheduleError(f"{where}: expected a mapping with weekday, time, zones, got {raw!r}")
    weekday = raw.get("weekday")
    if isinstance(weekday, str) and weekday.lower() in WEEKDAYS:
        weekday = WEEKDAYS.index(weekday.lower())
    if isinstance(weekday, bool) or not isinstance(weekday, int) or not 0 <= weekday <= 6:
        raise ScheduleError(f"{where}: weekday must be 0 (Monday) to 6 (Sunday) or a day name, got {weekday!r}")
    time = raw.get("time")
    if not isinstance(time, str) or not _TIME.match(time):
        raise ScheduleError(f"{where}: time must be 'HH:MM' (24 h), got {time!r}")
    zones = raw.get("zones")
    if not isinstance(zones, (list, tuple)) or not zones or not all(isinstance(z, str) and z for z in zones):
        raise ScheduleError(f"{where}: zones must be a non-empty list of zone names, got {zones!r}")
    start_zone = raw.get("start_zone", zones[0])
    if not isinstance(start_zone, str) or not start_zone:
        raise ScheduleError(f"{where}: start_zone must be a zone name, got {start_zone!r}")
    return ScheduleEntry(entry_id if entry_id is not None else index, weekday, time, start_zone, tuple(zones))


class WeeklyScheduler:
    def __init__(self, entries, tz):
        """entries: ScheduleEntry list; tz: a datetime.tzinfo for the weekday and time of the entries."""
        self.entries = list(entries)
        self.tz = tz

    def to_datetime(self, ros_time_s):
        return datetime.datetime.fromtimestamp(ros_time_s, tz=self.tz)

    def due(self, previous_s, now_s):
        """Entries whose occurrence falls in (previous_s, now_s], with that occurrence time [s], in time order.

        A clock going backwards (a restarted simulation) yields nothing: the caller starts again from now."""
        if now_s <= previous_s:
            return []
        start, end = self.to_datetime(previous_s), self.to_datetime(now_s)
        found = []
        day = start.date()
        while day <= end.date():
            for entry in self.entries:
                if day.weekday() != entry.weekday:
                    continue
                occurrence = datetime.datetime.combine(day, datetime.time(entry.minutes // 60, entry.minutes % 60),
                                                       tzinfo=self.tz)
                if start < occurrence <= end:
                    found.append((occurrence.timestamp(), entry))
            day += datetime.timedelta(days=1)
        return sorted(found, key=lambda pair: (pair[0], pair[1].id))

    def next_due(self, now_s, horizon_days=8):
        """The next occurrence after now_s as (time [s], entry), or None without entries."""
        found = self.due(now_s, now_s + horizon_days * 86400.0)
        return found[0] if found else None


def skip_reason(machine):
    """Why a due mission cannot start now (busy, low battery, emergency stop), or "" when it can."""
    if machine.state != "IDLE":
        return f"busy: task {machine.task_id} ({machine.task_type}) is running"
    if machine.battery_low:
        return f"low battery: {machine.battery_fraction:.0%} < {machine.low_battery_fraction:.0%}"
    if machine.estop:
        return "emergency stop pressed"
    return ""
