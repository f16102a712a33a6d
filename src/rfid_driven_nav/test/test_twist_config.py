"""The twist generator and parameter validation."""
import math

import pytest

from rfid_driven_nav.config import ConfigError, NavConfig
from rfid_driven_nav.twist import TwistGenerator


def test_twist_goes_back_and_forth_within_amplitude_and_speed():
    gen = TwistGenerator(amplitude_rad=0.4, angular_speed_rad_s=0.2)
    assert gen.period_s == pytest.approx(8.0)
    dt = 0.1
    yaw, peak, signs = 0.0, 0.0, []
    for k in range(160):  # two periods at 10 Hz
        w = gen.angular_velocity(k * dt, dt)
        assert abs(w) <= 0.2 + 1e-9
        signs.append(math.copysign(1, w))
        yaw += w * dt
        peak = max(peak, abs(yaw))
    assert peak == pytest.approx(0.4)
    assert yaw == pytest.approx(0.0, abs=1e-9)  # no drift after whole periods
    reversals = sum(1 for a, b in zip(signs, signs[1:]) if a != b)
    assert reversals == 4


def test_twist_sampling_off_grid_does_not_drift():
    gen = TwistGenerator(0.35, 0.3)
    t, yaw = 0.0, 0.0
    for dt in [0.07, 0.13, 0.11] * 100:
        yaw += gen.angular_velocity(t, dt) * dt
        t += dt
        assert abs(yaw) <= 0.35 + 1e-9
    assert yaw == pytest.approx(gen.yaw_offset(t))


def test_twist_zero_amplitude_is_still():
    assert TwistGenerator(0.0, 0.3).angular_velocity(1.0, 0.1) == 0.0


def test_twist_rejects_bad_values():
    with pytest.raises(ValueError, match="angular_speed_rad_s"):
        TwistGenerator(0.3, -0.1)
    with pytest.raises(ValueError, match="amplitude_rad"):
        TwistGenerator(-0.3, 0.1)


def test_defaults_are_configuration_c():
    config = NavConfig()
    assert (config.th_journey, config.th_twist, config.twist_enabled, config.enabled) == (0.0, 1.0, True, True)


@pytest.mark.parametrize(("changes", "name"), [
    ({"th_journey": 1.0, "th_twist": 1.0}, "th_journey"),
    ({"th_journey": 2.0, "th_twist": 1.0}, "th_journey"),
    ({"th_journey": -1.0}, "th_journey"),
    ({"window_s": 0.0}, "window_s"),
    ({"window_s": -1.0}, "window_s"),
    ({"twist_angular_speed_rad_s": -0.2}, "twist_angular_speed_rad_s"),
    ({"twist_amplitude_rad": -0.1}, "twist_amplitude_rad"),
    ({"max_twist_s": 0.0}, "max_twist_s"),
    ({"watchdog_s": 0.0}, "watchdog_s"),
    ({"cooldown_s": -1.0}, "cooldown_s"),
    ({"window_s": "1"}, "window_s"),
    ({"window_s": float("nan")}, "window_s"),
    ({"enabled": 1}, "enabled"),
    ({"map_frame": ""}, "map_frame"),
    ({"th_twsit": 3.0}, "th_twsit"),
])
def test_invalid_values_name_the_parameter(changes, name):
    with pytest.raises(ConfigError, match=f"parameter '{name}'") as info:
        NavConfig.from_mapping(changes)
    assert info.value.name == name


def test_replace_keeps_old_on_error_and_accepts_ints_for_floats():
    config = NavConfig()
    with pytest.raises(ConfigError):
        config.replace(th_twist=0.0)
    assert config.th_twist == 1.0
    new = config.replace(th_twist=16, th_journey=8)
    assert new.th_twist == 16.0 and isinstance(new.th_twist, float)
