"""The validated configuration of the RFID-driven navigation control.

Why one flat, frozen object: parameters are read once at start (and replaced whole by a reconfigure),
so every check lives here and a bad value is refused with the name of the parameter, before anything
runs. The logic classes receive this object; they never read parameters themselves.
"""
import dataclasses
import math


class ConfigError(ValueError):
    """A parameter value is invalid; the message names the parameter and says what is allowed."""

    def __init__(self, name, message):
        super().__init__(f"parameter '{name}': {message}")
        self.name = name


@dataclasses.dataclass(frozen=True)
class NavConfig:
    """Every parameter of the control, the twist and the node (units in the names; REP 103).

    Defaults follow configuration C of thesis Table 5.3 (th_journey = 0, th_twist = 1, twisting on).
    """

    # Algorithm 2 and Table 5.3
    enabled: bool = True                    # False = configuration A (state DISABLED, never interrupts)
    twist_enabled: bool = True              # False = configuration B (stop only), True = configuration C
    th_twist: float = 1.0                   # R >= th_twist enters TWIST [items/s]
    th_journey: float = 0.0                 # R <= th_journey returns to JOURNEY [items/s]
    window_s: float = 1.0                   # T, width of the window of new identifications [s]
    start_in_twist: bool = True             # Algorithm 2 line 1: State <- Twist at the start of an inventory
    # node: is an inventory in progress at start? False: idle (DISABLED, never moves the base) until ~activate true
    start_active: bool = False
    # automatic thresholds per zone (auto.py; issue item 8, beyond the thesis)
    threshold_mode: str = "fixed"           # "fixed": th_twist / th_journey as set; "auto": set per zone from rho * v
    auto_twist_fraction: float = 0.1        # th_twist = this * rho * v (rho: new ids per metre, v: journey speed)
    auto_journey_ratio: float = 0.2         # th_journey = this * th_twist; 0 <= ratio < 1
    auto_horizon_m: float = 1.0             # rho and v are measured over the last this many metres travelled [m]
    auto_min_th_twist: float = 1.0          # lower clamp of the automatic th_twist [items/s]
    auto_max_th_twist: float = 64.0         # upper clamp of the automatic th_twist [items/s]
    auto_deadband_m: float = 0.02           # position steps below this are localisation jitter, not travel [m]
    auto_max_step_m: float = 0.5            # a larger step between observations is a relocalisation jump [m]
    # safeguards
    max_twist_s: float = 30.0               # longest stop per TWIST [s]; then JOURNEY is forced
    cooldown_s: float = 10.0                # after a forced resume, TWIST is held off this long at most [s]
    watchdog_s: float = 5.0                 # no reads at all for this long: warn and never stay stopped [s]
    max_stamp_ahead_s: float = 2.0          # read stamps later than clock + this are clamped to it [s]
    # twist behaviour (twist.py)
    twist_amplitude_rad: float = 0.35       # yaw swing either side of the heading at the stop [rad]
    twist_angular_speed_rad_s: float = 0.3  # |angular velocity| while twisting [rad/s]
    # node
    control_rate_hz: float = 10.0           # twist commands, safeguards [Hz]
    state_rate_hz: float = 2.0              # steady /rfid_nav/state publication (plus every change) [Hz]
    pose_rate_hz: float = 5.0               # tf lookups map -> base_footprint for the live inventory [Hz]
    map_frame: str = "map"
    base_frame: str = "base_footprint"
    store_dir: str = ""                     # "" = $ROS_HOME/rfid_driven_nav
    store_flush_s: float = 1.0              # count / best-RSSI updates are flushed at least this often [s]
    task_id: int = 0                        # written into the store's rows (the task manager's task id)
    zone: str = ""                          # written into the store's rows (mission manager's current zone)

    def __post_init__(self):
        self.validate()

    def validate(self):
        """Raise ConfigError naming the first invalid parameter."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            expected = field.type
            if expected is float:
                ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            elif expected is int:
                ok = isinstance(value, int) and not isinstance(value, bool)
            else:
                ok = isinstance(value, expected)
            if not ok:
                raise ConfigError(field.name, f"must be a finite {expected.__name__}, got {value!r}")
        positive = ("window_s", "max_twist_s", "watchdog_s", "control_rate_hz", "state_rate_hz", "pose_rate_hz",
                    "store_flush_s", "twist_angular_speed_rad_s", "auto_twist_fraction", "auto_horizon_m",
                    "auto_min_th_twist", "auto_max_step_m")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ConfigError(name, f"must be > 0, got {getattr(self, name)!r}")
        for name in ("th_journey", "cooldown_s", "max_stamp_ahead_s", "twist_amplitude_rad", "task_id",
                     "auto_journey_ratio", "auto_deadband_m"):
            if getattr(self, name) < 0:
                raise ConfigError(name, f"must be >= 0, got {getattr(self, name)!r}")
        if self.th_journey >= self.th_twist:
            raise ConfigError("th_journey", f"must be < th_twist (hysteresis of Algorithm 2), got th_journey="
                                            f"{self.th_journey!r} >= th_twist={self.th_twist!r}")
        if self.threshold_mode not in ("fixed", "auto"):
            raise ConfigError("threshold_mode", f"must be 'fixed' or 'auto', got {self.threshold_mode!r}")
        if self.auto_journey_ratio >= 1.0:
            raise ConfigError("auto_journey_ratio",
                              f"must be < 1 (th_journey < th_twist), got {self.auto_journey_ratio!r}")
        if self.auto_max_th_twist < self.auto_min_th_twist:
            raise ConfigError("auto_max_th_twist", f"must be >= auto_min_th_twist={self.auto_min_th_twist!r}, "
                                                   f"got {self.auto_max_th_twist!r}")
        if self.auto_max_step_m <= self.auto_deadband_m:
            raise ConfigError("auto_max_step_m", f"must be > auto_deadband_m={self.auto_deadband_m!r}, "
                                                 f"got {self.auto_max_step_m!r}")
        if self.twist_amplitude_rad > math.pi:
            raise ConfigError("twist_amplitude_rad", f"must be <= pi, got {self.twist_amplitude_rad!r}")
        for name in ("map_frame", "base_frame"):
            if not getattr(self, name):
                raise ConfigError(name, "must be a non-empty tf frame name")

    @classmethod
    def names(cls):
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_mapping(cls, values):
        """Build from a mapping of parameter name -> value (rosparam, YAML); unknown names are refused."""
        unknown = sorted(set(values) - set(cls.names()))
        if unknown:
            raise ConfigError(unknown[0], f"unknown parameter; known ones are {', '.join(cls.names())}")
        coerced = {}
        for field in dataclasses.fields(cls):
            if field.name in values:
                value = values[field.name]
                # YAML and rosparam give 1 for 1.0: accept ints where a float is meant.
                if field.type is float and isinstance(value, int) and not isinstance(value, bool):
                    value = float(value)
                coerced[field.name] = value
        return cls(**coerced)

    def replace(self, **changes):
        """A new validated config with `changes` applied; raises ConfigError and leaves self unchanged."""
        return self.from_mapping({**dataclasses.asdict(self), **changes})

    def as_dict(self):
        return dataclasses.asdict(self)
