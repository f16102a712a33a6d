"""Battery of the base: drains with time and motion, published as sensor_msgs/BatteryState.

The reference robot runs up to 10 hours on one charge (thesis §4.2.2): with the defaults (about 830 Wh,
70 W at rest for the computer, readers and sensors, plus up to 50 W when driving and turning) a
robot that drives half of the time at 0.5 m/s lasts about 10 hours. The `battery_drain` fault
multiplies the power drawn, so a test sees a low battery in seconds. No rospy here.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class BatteryConfig:
    capacity_ah: float = 35.0           # design capacity [Ah]
    voltage_full_v: float = 25.5        # open-circuit voltage when full [V]
    voltage_empty_v: float = 22.0       # open-circuit voltage when empty [V]
    idle_power_w: float = 70.0          # computer, readers, sensors [W]
    linear_power_w_per_mps: float = 60.0   # drive motors per unit linear speed [W/(m/s)]
    angular_power_w_per_radps: float = 20.0  # drive motors per unit angular speed [W/(rad/s)]
    initial_percentage: float = 1.0     # charge at start, 0-1

    @property
    def nominal_voltage_v(self):
        return (self.voltage_full_v + self.voltage_empty_v) / 2.0


@dataclass(frozen=True)
class BatteryReading:
    """What /battery_state reports: voltage [V], current [A] (negative: discharging), charge [Ah], 0-1."""

    voltage_v: float
    current_a: float
    charge_ah: float
    capacity_ah: float
    percentage: float
    power_w: float


class Battery:
    """Coulomb counting on a linear open-circuit voltage curve."""

    def __init__(self, config):
        self.config = config
        self.charge_ah = config.capacity_ah * config.initial_percentage
        self.drain_factor = 1.0
        self._current_a = 0.0
        self._power_w = 0.0

    @property
    def percentage(self):
        return max(0.0, min(1.0, self.charge_ah / self.config.capacity_ah))

    def voltage_v(self):
        cfg = self.config
        return cfg.voltage_empty_v + (cfg.voltage_full_v - cfg.voltage_empty_v) * self.percentage

    def step(self, linear_mps, angular_radps, dt_s):
        """Draw the power of `dt_s` [s] at the given base speeds; returns the reading after it."""
        cfg = self.config
        power = self.drain_factor * (cfg.idle_power_w + cfg.linear_power_w_per_mps * abs(linear_mps)
                                     + cfg.angular_power_w_per_radps * abs(angular_radps))
        current = power / self.voltage_v() if self.charge_ah > 0 else 0.0
        self.charge_ah = max(0.0, self.charge_ah - current * dt_s / 3600.0)
        self._current_a, self._power_w = current, power
        return self.reading()

    def reading(self):
        return BatteryReading(self.voltage_v(), -self._current_a, self.charge_ah, self.config.capacity_ah,
                              self.percentage, self._power_w)
