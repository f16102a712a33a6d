"""amcl stand-in: initial-pose convergence, jumps, noise; pose history (gmapping stand-in: test_mapping_standin.py)."""
import math

import numpy as np
import pytest

from advanrobot_sim.localization_standin import AmclUpdateRule, LocalizationConfig, LocalizationStandin
from advanrobot_sim.se2 import compose, distance

PERFECT = LocalizationConfig(noise_scale=0.0)


def test_estimate_is_the_truth_without_initial_pose_or_noise():
    loc = LocalizationStandin(PERFECT)
    loc.update(5.0, 1.0)
    pose, cov = loc.estimate((1.0, 2.0, 0.5), 10.0)
    assert pose == pytest.approx((1.0, 2.0, 0.5))
    assert cov[0] > 0 and cov[7] > 0 and cov[35] > 0


def test_wrong_initial_pose_is_believed_then_converges_as_the_filter_updates():
    loc = LocalizationStandin(LocalizationConfig(noise_scale=0.0, convergence_updates=10))
    truth = (2.0, 1.0, 0.0)
    loc.set_initial_pose((3.0, 1.5, 0.4), truth)
    held, cov_held = loc.estimate(truth)
    assert held == pytest.approx((3.0, 1.5, 0.4))  # the first pose after /initialpose is the one given
    assert loc.estimate(truth)[0] == pytest.approx(held)  # no update (the robot stands): no convergence
    errors = []
    for _ in range(3):
        loc.update(0.2, 0.0)
        errors.append(distance(loc.estimate(truth)[0], truth))
    assert errors[0] > errors[1] > errors[2] > 0
    for _ in range(15):  # 95 % gone after convergence_updates; below 1 % the offset is dropped
        loc.update(0.2, 0.0)
    final, cov_final = loc.estimate(truth)
    assert final == pytest.approx(truth, abs=1e-9)
    assert cov_final[0] < cov_held[0]  # the spread shrinks as it converges


def test_the_offset_moves_with_the_robot_while_converging():
    loc = LocalizationStandin(PERFECT)
    loc.set_initial_pose((1.0, 0.5, 0.0), (0.0, 0.0, 0.0))
    moved = loc.estimate((10.0, 0.0, math.pi / 2))[0]
    assert moved == pytest.approx(compose((10.0, 0.0, math.pi / 2), (1.0, 0.5, 0.0)))


def test_jump_is_kept_until_next_initial_pose():
    loc = LocalizationStandin(PERFECT)
    loc.add_jump(0.5, -0.2, 0.1)
    truth = (1.0, 1.0, 0.0)
    assert loc.estimate(truth)[0] == pytest.approx((1.5, 0.8, 0.1))
    for _ in range(100):
        loc.update(1.0, 0.0)
    assert loc.estimate(truth)[0] == pytest.approx((1.5, 0.8, 0.1))
    loc.set_initial_pose(truth, truth)
    assert loc.estimate(truth)[0] == pytest.approx(truth)


def test_the_simulators_fault_offset_jumps_by_its_changes_and_a_repeat_changes_nothing():
    loc = LocalizationStandin(PERFECT)
    truth = (1.0, 1.0, 0.0)
    assert loc.set_fault_offset(0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)  # the latched value at connection
    assert loc.set_fault_offset(0.5, -0.2, 0.1) == pytest.approx((0.5, -0.2, 0.1))
    assert loc.set_fault_offset(0.5, -0.2, 0.1) == pytest.approx((0.0, 0.0, 0.0))  # re-delivered
    assert loc.estimate(truth)[0] == pytest.approx((1.5, 0.8, 0.1))
    loc.set_initial_pose(truth, truth)  # an operator's pose ends the jump, the fault stays
    assert loc.estimate(truth)[0] == pytest.approx(truth)
    assert loc.set_fault_offset(0.5, -0.2, 0.1) == pytest.approx((0.0, 0.0, 0.0))
    assert loc.estimate(truth)[0] == pytest.approx(truth)
    assert loc.set_fault_offset(0.0, 0.0, 0.0) == pytest.approx((-0.5, 0.2, -0.1))  # the fault cleared
    assert loc.estimate(truth)[0] == pytest.approx((0.5, 1.2, -0.1))


def test_the_start_pose_keeps_a_jump_an_operators_pose_ends():
    loc = LocalizationStandin(PERFECT)
    truth = (2.0, 0.0, 0.0)
    loc.set_fault_offset(0.3, 0.0, 0.0)
    loc.set_initial_pose(truth, truth, clear_jump=False)
    assert loc.estimate(truth)[0] == pytest.approx((2.3, 0.0, 0.0))
    loc.set_initial_pose(truth, truth)
    assert loc.estimate(truth)[0] == pytest.approx(truth)


def _drive(loc, metres, step=0.1):
    """Errors (position [m], |yaw| [rad]) of the estimate along a straight drive, one update per step."""
    pos, yaw = [], []
    for _ in range(int(round(metres / step))):
        loc.update(step, 0.0)
        p, _ = loc.estimate((0.0, 0.0, 0.0))
        pos.append(math.hypot(p[0], p[1]))
        yaw.append(abs(p[2]))
    return np.array(pos), np.array(yaw)


def test_default_error_matches_real_amcl_in_the_aisles():
    # issue 21: real amcl on demo_store, 0.11 m mean and 0.33 m p95 (runs: 0.09-0.13 m mean, 0.20-0.37 m p95);
    # about 1 degree of heading error. 300 m per seed, an update every 0.1 m (field update_min_d).
    means, p95s, yaws = [], [], []
    for seed in range(8):
        pos, yaw = _drive(LocalizationStandin(seed=seed), 300.0)
        means.append(pos.mean())
        p95s.append(np.percentile(pos, 95))
        yaws.append(np.degrees(yaw.mean()))
    assert 0.09 <= np.mean(means) <= 0.13, means
    assert 0.27 <= np.mean(p95s) <= 0.40, p95s
    assert 0.5 <= np.mean(yaws) <= 1.2, yaws


def test_error_is_correlated_jumps_and_repeats_with_the_seed():
    pos, _ = _drive(LocalizationStandin(seed=4), 300.0)
    # slowly varying: consecutive updates 0.1 m apart differ far less than the error itself
    assert np.median(np.abs(np.diff(pos))) < 0.2 * np.median(pos)
    # occasional jumps: a few steps change the error by more than 0.15 m, most do not
    big = np.abs(np.diff(pos)) > 0.15
    assert 1 <= big.sum() <= 0.02 * len(pos)
    again, _ = _drive(LocalizationStandin(seed=4), 300.0)
    assert np.array_equal(pos, again)
    other, _ = _drive(LocalizationStandin(seed=5), 300.0)
    assert not np.array_equal(pos, other)


def test_error_does_not_change_while_the_robot_stands_and_scale_zero_is_perfect():
    loc = LocalizationStandin(seed=1)
    _drive(loc, 20.0)
    before = loc.estimate((0.0, 0.0, 0.0))[0]
    loc.update(0.0, 0.0)
    assert loc.estimate((0.0, 0.0, 0.0))[0] == pytest.approx(before)
    pos, yaw = _drive(LocalizationStandin(LocalizationConfig(noise_scale=0.0), seed=1), 50.0)
    assert pos.max() == 0.0 and yaw.max() == 0.0


def test_an_obstacle_ahead_or_behind_fixes_the_along_heading_error():
    # at an aisle's end the laser sees the end: real amcl is well placed there (issue 21: a few cm in open places)
    free, fixed = [], []
    for seed in range(5):
        for is_fixed, out in ((False, free), (True, fixed)):
            loc = LocalizationStandin(seed=seed)
            for _ in range(1000):
                loc.update(0.1, 0.0, fixed=is_fixed)
                out.append(abs(loc.filter_error()[0]))
    assert np.mean(fixed) < 0.03 < 0.05 < np.mean(free)


def test_off_the_map_the_error_grows_like_odometry_alone():
    # a map amcl holds that does not cover the robot (use_map_topic false after change_map): 30 m driven
    errors = {True: [], False: []}
    for seed in range(10):
        for on_map in (True, False):
            loc = LocalizationStandin(seed=seed)
            for _ in range(300):
                loc.update(0.1, 0.0, on_map=on_map)
            errors[on_map].append(distance(loc.estimate((0.0, 0.0, 0.0))[0], (0.0, 0.0, 0.0)))
    assert np.mean(errors[False]) > 1.5 * np.mean(errors[True])
    assert np.mean(errors[False]) > 0.4


def test_noise_has_the_configured_spread():
    loc = LocalizationStandin(LocalizationConfig(noise_scale=0.0, noise_xy=0.05, noise_yaw=0.02), seed=3)
    poses = np.array([loc.estimate((0.0, 0.0, 0.0), float(t))[0] for t in range(2000)])
    assert np.std(poses[:, 0]) == pytest.approx(0.05, rel=0.1)
    assert np.std(poses[:, 2]) == pytest.approx(0.02, rel=0.1)
    assert abs(np.mean(poses[:, 1])) < 0.01


def test_map_to_odom_composes_back_to_the_estimate():
    est, odom = (3.0, 2.0, 1.0), (0.5, -0.3, 0.2)
    m2o = LocalizationStandin.map_to_odom(est, odom)
    assert compose(m2o, odom) == pytest.approx(est)


def test_bad_localization_parameter_is_named():
    with pytest.raises(ValueError, match="convergence_updates"):
        LocalizationConfig(convergence_updates=0).validate()
    with pytest.raises(ValueError, match="noise_scale"):
        LocalizationConfig(noise_scale=-1.0).validate()


def test_amcl_update_rule_is_amcl_nodes():
    rule = AmclUpdateRule(update_min_d=0.2, update_min_a=0.5, resample_interval=2)
    assert rule.on_scan((0.0, 0.0, 0.0)) == (False, True, (0.0, 0.0))  # the first scan: force_publication
    assert rule.on_scan((0.15, 0.15, 0.3))[0] is False  # x and y are compared one by one, as amcl does
    updated, publish, (d, a) = rule.on_scan((0.25, 0.0, 0.0))
    assert updated and not publish and d == pytest.approx(0.25)  # resample_interval 2: the first update only
    assert rule.on_scan((0.25, 0.0, 0.6))[:2] == (True, True)  # rotation; the second update resamples
    assert rule.on_scan((0.25, 0.0, 0.6))[0] is False
    rule.force_update = True  # request_nomotion_update
    assert rule.on_scan((0.25, 0.0, 0.6))[0] is True
    rule.reinitialise()  # /initialpose or a new map
    assert rule.on_scan((9.0, 9.0, 0.0))[:2] == (False, True)
    with pytest.raises(ValueError, match="resample_interval"):
        AmclUpdateRule(resample_interval=0)


def test_pose_history_interpolates_at_a_stamp():
    from advanrobot_sim.se2 import PoseHistory

    h = PoseHistory(span_s=1.0)
    h.add(10.0, (0.0, 0.0, 3.0))
    h.add(10.1, (0.1, 0.0, -3.0))  # crosses ±pi
    assert h.at(10.05)[:2] == pytest.approx((0.05, 0.0))
    assert abs(math.remainder(h.at(10.05)[2] - math.pi, 2 * math.pi)) < 0.15
    assert h.at(9.0) is None and h.at(10.2) is None
    h.add(12.0, (1.0, 1.0, 0.0))
    assert h.at(10.05) is None  # older than the span
