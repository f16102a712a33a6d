"""Automatic thresholds per zone (auto.py): density x speed, clamps, the fixed pair before calibration, reset."""
import math

import pytest

from rfid_driven_nav.auto import AutoThresholds
from rfid_driven_nav.config import ConfigError, NavConfig


def cfg(**changes):
    base = {"threshold_mode": "auto", "th_twist": 3.0, "th_journey": 1.0, "auto_twist_fraction": 0.5,
            "auto_journey_ratio": 0.25, "auto_horizon_m": 1.0, "auto_min_th_twist": 1.0, "auto_max_th_twist": 40.0}
    return NavConfig(**{**base, **changes})


def drive(auto, t0_s, x0_m, metres, speed_m_s, ids_per_m, inventory0, dt_s=0.1, twisting=False):
    """Travel `metres` along x at `speed_m_s`, identifying `ids_per_m` new items per metre; returns the end state."""
    steps = int(round(metres / (speed_m_s * dt_s)))
    t, x, inventory = t0_s, x0_m, inventory0
    pair = None
    for k in range(1, steps + 1):
        t = t0_s + k * dt_s
        x = x0_m + k * speed_m_s * dt_s
        inventory = inventory0 + int(round(ids_per_m * (x - x0_m)))
        pair = auto.observe(t, x, 0.0, inventory, twisting)
    return t, x, inventory, pair


def test_fixed_pair_until_the_horizon_is_travelled_then_fraction_of_density_times_speed():
    auto = AutoThresholds(cfg())
    t, x, inv, pair = drive(auto, 0.0, 0.0, 0.9, 0.2, ids_per_m=100, inventory0=0)
    assert pair == (3.0, 1.0) and not auto.calibrated
    assert math.isnan(auto.estimate().density_items_m)
    t, x, inv, pair = drive(auto, t, x, 0.5, 0.2, ids_per_m=100, inventory0=inv)
    assert auto.calibrated
    # rho = 100 items/m, v = 0.2 m/s: th_twist = 0.5 * 20 = 10 items/s, th_journey = 0.25 * 10
    assert pair[0] == pytest.approx(10.0, rel=0.05) and pair[1] == pytest.approx(0.25 * pair[0])
    estimate = auto.estimate()
    assert estimate.density_items_m == pytest.approx(100.0, rel=0.05)
    assert estimate.journey_speed_m_s == pytest.approx(0.2, rel=0.05)
    assert estimate.paused_fraction == 0.0


def test_follows_the_density_of_the_last_metres_down_on_ground_already_read():
    auto = AutoThresholds(cfg())
    t, x, inv, pair = drive(auto, 0.0, 0.0, 2.0, 0.25, ids_per_m=120, inventory0=0)
    assert pair[0] == pytest.approx(15.0, rel=0.05)
    # second pass: the ground is read, 4 new ids per metre -> 0.5 * 4 * 0.25 = 0.5 < min -> clamped to 1
    t, x, inv, pair = drive(auto, t, x, 1.2, 0.25, ids_per_m=4, inventory0=inv)
    assert pair == (1.0, 0.25)


def test_clamped_above():
    auto = AutoThresholds(cfg(auto_max_th_twist=12.0))
    _t, _x, _inv, pair = drive(auto, 0.0, 0.0, 1.5, 0.3, ids_per_m=1000, inventory0=0)
    assert pair == (12.0, 3.0)


def test_reads_while_stopped_count_against_the_metres_so_stops_do_not_ratchet_the_pair_down():
    auto = AutoThresholds(cfg())
    t, x, inv, _pair = drive(auto, 0.0, 0.0, 1.2, 0.2, ids_per_m=50, inventory0=0)
    # a 10 s stop at x reading 40 more items: no travel, 40 ids, twist time
    for k in range(1, 101):
        pair = auto.observe(t + 0.1 * k, x, 0.0, inv + int(0.4 * k), twisting=True)
    t, inv = t + 10.0, inv + 40
    # ids over the horizon (~1 m) include the stop's: density (50 + 40)/1 m, speed unchanged (only journey time)
    assert pair[0] == pytest.approx(0.5 * 90 * 0.2, rel=0.1)
    estimate = auto.estimate()
    assert estimate.journey_speed_m_s == pytest.approx(0.2, rel=0.05)
    assert estimate.paused_fraction == pytest.approx(10.0 / 15.0, rel=0.1)


def test_jitter_and_jumps_are_not_travel_and_unknown_pose_is_ignored():
    auto = AutoThresholds(cfg(auto_deadband_m=0.02, auto_max_step_m=0.5))
    auto.observe(0.0, 0.0, 0.0, 0, False)
    for k in range(1, 200):  # 1 cm localisation jitter while standing
        auto.observe(0.1 * k, 0.01 * (k % 2), 0.0, 0, False)
    assert auto.estimate().distance_m == 0.0
    auto.observe(20.0, 3.0, 0.0, 0, False)  # relocalisation jump of 3 m
    assert auto.estimate().distance_m == 0.0
    auto.observe(20.1, math.nan, math.nan, 0, False)
    auto.observe(20.2, 3.1, 0.0, 0, False)
    assert auto.estimate().distance_m == pytest.approx(0.1)


def test_reset_per_zone_forgets_the_measurement_and_restores_the_fixed_pair():
    auto = AutoThresholds(cfg())
    t, x, inv, pair = drive(auto, 0.0, 0.0, 2.0, 0.2, ids_per_m=200, inventory0=0)
    assert auto.calibrated and pair != (3.0, 1.0)
    auto.reset()
    assert not auto.calibrated and auto.estimate().distance_m == 0.0
    # the node's inventory was emptied by ~reset too: counting starts again from the new size
    _t, _x, _inv, pair = drive(auto, t, x, 0.5, 0.2, ids_per_m=200, inventory0=0)
    assert pair == (3.0, 1.0)


def test_inventory_emptied_under_it_restarts_the_count():
    auto = AutoThresholds(cfg())
    t, x, _inv, _pair = drive(auto, 0.0, 0.0, 1.5, 0.2, ids_per_m=100, inventory0=0)
    _t, _x, _inv, pair = drive(auto, t, x, 1.5, 0.2, ids_per_m=10, inventory0=0)  # inventory back to 0
    assert pair[0] == pytest.approx(1.0) or pair[0] == pytest.approx(0.5 * 10 * 0.2, rel=0.1)
    assert pair[0] >= 1.0


def test_reconfigure_changes_the_fixed_pair_before_calibration():
    auto = AutoThresholds(cfg())
    auto.reconfigure(cfg(th_twist=5.0, th_journey=2.0))
    assert auto.observe(0.0, 0.0, 0.0, 0, False) == (5.0, 2.0)


@pytest.mark.parametrize("name, value", [
    ("threshold_mode", "smart"), ("auto_twist_fraction", 0.0), ("auto_journey_ratio", 1.0),
    ("auto_journey_ratio", -0.1), ("auto_horizon_m", 0.0), ("auto_min_th_twist", 0.0),
    ("auto_max_th_twist", 0.5), ("auto_deadband_m", -0.01), ("auto_max_step_m", 0.01)])
def test_bad_auto_parameters_are_refused_naming_them(name, value):
    with pytest.raises(ConfigError, match=f"parameter '{name}'"):
        cfg(**{name: value})
