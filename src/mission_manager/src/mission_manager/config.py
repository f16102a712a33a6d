"""The mission manager's parameters, read once and validated (every one is documented in the README)."""
import dataclasses
import math
import os
import shlex


class ConfigError(ValueError):
    """A parameter has a bad value; the message names the parameter and what is expected."""


def _number(get, name, default, low=None, high=None, low_open=False):
    value = get(name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"parameter ~{name} must be a number, got {value!r}")
    value = float(value)
    if low is not None and (value < low or (low_open and value == low)):
        raise ConfigError(f"parameter ~{name} must be {'>' if low_open else '>='} {low}, got {value}")
    if high is not None and value > high:
        raise ConfigError(f"parameter ~{name} must be <= {high}, got {value}")
    return value


def _integer(get, name, default, low):
    value = get(name, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"parameter ~{name} must be an integer >= {low}, got {value!r}")
    return value


def _bool(get, name, default):
    value = get(name, default)
    if not isinstance(value, bool):
        raise ConfigError(f"parameter ~{name} must be true or false, got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class MissionManagerConfig:
    site_dir: str
    map_saver_cmd: tuple              # argv; the map basename is appended
    map_saver_timeout_s: float
    max_offset_fraction: float
    settle_s: float
    cross_timeout_s: float
    goto_end_after_dispatch: bool
    remap_skip_fraction: float
    remap_scan_fraction: float
    layout_tolerance_m: float
    layout_scan_period_s: float
    recognition_poll_s: float
    server_timeout_s: float
    initial_pose_std_xy_m: float
    initial_pose_std_yaw_rad: float
    image_max_age_s: float
    tuning_miss_tolerance: float
    tuning_history: int
    tuning_confidence_z: float
    tuning_max_trials: int

    @classmethod
    def from_params(cls, get):
        """`get(name, default)` returns the private parameter `name` (rospy.get_param("~" + name, default))."""
        site_dir = get("site_dir", "")
        if not isinstance(site_dir, str) or not site_dir:
            raise ConfigError("parameter ~site_dir must name the site folder (the one holding site.yaml)")
        if not os.path.isdir(site_dir):
            raise ConfigError(f"parameter ~site_dir: {site_dir!r} is not a folder")
        cmd = get("map_saver_cmd", "rosrun map_server map_saver -f")
        try:
            argv = tuple(shlex.split(cmd)) if isinstance(cmd, str) else ()
        except ValueError:
            argv = ()
        if not argv:
            raise ConfigError(f"parameter ~map_saver_cmd must be a command line such as "
                              f"'rosrun map_server map_saver -f', got {cmd!r}")
        return cls(
            site_dir=os.path.abspath(site_dir),
            map_saver_cmd=argv,
            map_saver_timeout_s=_number(get, "map_saver_timeout_s", 60.0, 0.0, low_open=True),
            max_offset_fraction=_number(get, "max_offset_fraction", 0.2, 0.0, 0.5, low_open=True),
            settle_s=_number(get, "settle_s", 1.0, 0.0),
            cross_timeout_s=_number(get, "cross_timeout_s", 300.0, 0.0, low_open=True),
            goto_end_after_dispatch=_bool(get, "goto_end_after_dispatch", True),
            remap_skip_fraction=_number(get, "remap_skip_fraction", 0.3, 0.0, 1.0, low_open=True),
            remap_scan_fraction=_number(get, "remap_scan_fraction", 0.25, 0.0, 1.0, low_open=True),
            layout_tolerance_m=_number(get, "layout_tolerance_m", 0.3, 0.0, low_open=True),
            layout_scan_period_s=_number(get, "layout_scan_period_s", 1.0, 0.0, low_open=True),
            recognition_poll_s=_number(get, "recognition_poll_s", 0.5, 0.0, low_open=True),
            server_timeout_s=_number(get, "server_timeout_s", 10.0, 0.0, low_open=True),
            initial_pose_std_xy_m=_number(get, "initial_pose_std_xy_m", 0.1, 0.0),
            initial_pose_std_yaw_rad=_number(get, "initial_pose_std_yaw_rad", 0.1, 0.0),
            image_max_age_s=_number(get, "image_max_age_s", 2.0, 0.0, low_open=True),
            tuning_miss_tolerance=_number(get, "tuning_miss_tolerance", 0.001, 0.0, 0.5),
            tuning_history=_integer(get, "tuning_history", 12, 8),
            tuning_confidence_z=_number(get, "tuning_confidence_z", 1.28, 0.0, 5.0),
            tuning_max_trials=_integer(get, "tuning_max_trials", 3, 1),
        )
