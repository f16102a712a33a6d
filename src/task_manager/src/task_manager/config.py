"""The task manager's parameters, read once and validated (every one is documented in the README)."""
import dataclasses
import math
import os
import re
import shlex

from dateutil import tz as dateutil_tz

from task_manager.scheduler import ScheduleError, parse_entry


class ConfigError(ValueError):
    """A parameter has a bad value; the message names the parameter and what is expected."""


def _number(get, name, default, low, high=None):
    value = get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"parameter ~{name} must be a number, got {value!r}")
    if value < low or (high is not None and value > high):
        raise ConfigError(f"parameter ~{name} must be in [{low}, {high if high is not None else 'inf'}], got {value}")
    return float(value)


def _bool(get, name, default):
    value = get(name, default)
    if not isinstance(value, bool):
        raise ConfigError(f"parameter ~{name} must be true or false, got {value!r}")
    return value


def _command(get, name, default):
    value = get(name, default)
    try:
        argv = tuple(shlex.split(value)) if isinstance(value, str) else ()
    except ValueError:
        argv = ()
    if not argv:
        raise ConfigError(f"parameter ~{name} must be a command line, got {value!r}")
    return argv


@dataclasses.dataclass(frozen=True)
class TaskManagerConfig:
    db_path: str
    bag_dir: str
    bag_cmd: tuple
    low_battery_fraction: float
    sim: bool
    allow_power_commands: bool
    halt_cmd: tuple
    reboot_cmd: tuple
    schedule: tuple             # ScheduleEntry, from the ~schedule parameter
    timezone: object            # tzinfo of the schedule
    server_timeout_s: float
    status_period_s: float

    @classmethod
    def from_params(cls, get, ros_home):
        """`get(name, default)` reads the private parameter `name`; ros_home is $ROS_HOME (or ~/.ros)."""
        base = os.path.join(ros_home, "advanrobot")
        db_path = get("db_path", os.path.join(base, "tasks.sqlite"))
        if not isinstance(db_path, str) or not db_path:
            raise ConfigError(f"parameter ~db_path must be a file path, got {db_path!r}")
        bag_dir = get("bag_dir", os.path.join(base, "bags"))
        if not isinstance(bag_dir, str) or not bag_dir:
            raise ConfigError(f"parameter ~bag_dir must be a folder path, got {bag_dir!r}")
        raw_schedule = get("schedule", [])
        if not isinstance(raw_schedule, list):
            raise ConfigError(f"parameter ~schedule must be a list of {{weekday, time, zones}}, got {raw_schedule!r}")
        try:
            schedule = tuple(parse_entry(raw, i) for i, raw in enumerate(raw_schedule))
        except ScheduleError as err:
            raise ConfigError(f"parameter ~{err}") from None
        tz_name = get("timezone", "UTC")
        tz = _time_zone(tz_name)
        if tz is None:
            raise ConfigError(f"parameter ~timezone must be an IANA time zone such as 'Europe/Madrid', "
                              f"got {tz_name!r}")
        return cls(
            db_path=os.path.abspath(os.path.expanduser(db_path)),
            bag_dir=os.path.abspath(os.path.expanduser(bag_dir)),
            bag_cmd=_command(get, "bag_cmd", "rosrun rosbag record"),
            low_battery_fraction=_number(get, "low_battery_fraction", 0.2, 0.0, 0.99),
            sim=_bool(get, "sim", False),
            allow_power_commands=_bool(get, "allow_power_commands", False),
            halt_cmd=_command(get, "halt_cmd", "sudo systemctl poweroff"),
            reboot_cmd=_command(get, "reboot_cmd", "sudo systemctl reboot"),
            schedule=schedule,
            timezone=tz,
            server_timeout_s=_number(get, "server_timeout_s", 10.0, 0.1),
            status_period_s=_number(get, "status_period_s", 1.0, 0.05),
        )


_IANA_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_+\-]*(/[A-Za-z0-9_+\-]+)*")


def _time_zone(name):
    """The tzinfo of an IANA zone name, or None when there is no such zone.

    dateutil rather than the standard zoneinfo: zoneinfo needs Python 3.9, and Noetic robots run 3.8; dateutil reads
    the same system tz database. Only names: dateutil would also take a file path, and "" would mean the local zone.
    """
    if not isinstance(name, str) or not _IANA_NAME.fullmatch(name):
        return None
    try:
        return dateutil_tz.gettz(name)
    except (ValueError, OSError):
        return None
