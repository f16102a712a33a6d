"""Battery: drains with time and faster with motion; the drain fault multiplies it."""
import pytest

from advanrobot_sim.battery import Battery, BatteryConfig


def run(battery, v, w, seconds, dt=1.0):
    reading = None
    for _ in range(int(seconds / dt)):
        reading = battery.step(v, w, dt)
    return reading


def test_drains_with_time_and_more_with_motion():
    idle, moving = Battery(BatteryConfig()), Battery(BatteryConfig())
    r_idle = run(idle, 0.0, 0.0, 3600)
    r_move = run(moving, 0.5, 0.5, 3600)
    assert 0.0 < r_move.percentage < r_idle.percentage < 1.0
    assert r_idle.current_a < 0                           # discharging
    # 70 W for an hour, drawn at about 25.3 V (near full) from 35 Ah.
    assert 1.0 - r_idle.percentage == pytest.approx(70.0 / 25.3 / 35.0, rel=0.02)
    assert r_move.voltage_v < r_idle.voltage_v


def test_reference_robot_lasts_about_ten_hours():
    b = Battery(BatteryConfig())
    hours = 0
    while b.percentage > 0 and hours < 30:
        run(b, 0.25, 0.1, 3600, dt=10.0)
        hours += 1
    assert 8 <= hours <= 13                                # thesis §4.2.2: up to 10 hours


def test_drain_factor_speeds_up_the_drain_and_battery_never_goes_negative():
    normal, fast = Battery(BatteryConfig()), Battery(BatteryConfig())
    fast.drain_factor = 100.0
    run(normal, 0.0, 0.0, 60)
    run(fast, 0.0, 0.0, 60)
    assert (1 - fast.percentage) == pytest.approx(100 * (1 - normal.percentage), rel=0.1)
    run(fast, 0.0, 0.0, 36000)
    assert fast.percentage == 0.0 and fast.charge_ah == 0.0
