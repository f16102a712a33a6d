"""amcl stand-in: initial-pose convergence, jumps, noise; pose history (gmapping stand-in: test_mapping_standin.py)."""
import math

import numpy as np
import pytest

from advanrobot_sim.localization_standin import LocalizationConfig, LocalizationStandin
from advanrobot_sim.se2 import compose, distance


def test_estimate_is_the_truth_without_initial_pose_or_noise():
    loc = LocalizationStandin()
    pose, cov = loc.estimate((1.0, 2.0, 0.5), 10.0)
    assert pose == pytest.approx((1.0, 2.0, 0.5))
    assert cov[0] > 0 and cov[7] > 0 and cov[35] > 0


def test_wrong_initial_pose_is_believed_then_converges():
    cfg = LocalizationConfig(convergence_time=3.0, initial_pose_hold=1.0)
    loc = LocalizationStandin(cfg)
    truth = (2.0, 1.0, 0.0)
    loc.set_initial_pose((3.0, 1.5, 0.4), truth, now_s=100.0)
    held, cov_held = loc.estimate(truth, 100.5)
    assert held == pytest.approx((3.0, 1.5, 0.4))
    errors = [distance(loc.estimate(truth, 100.0 + t)[0], truth) for t in (1.5, 2.5, 3.5)]
    assert errors[0] > errors[1] > errors[2] > 0
    final, cov_final = loc.estimate(truth, 106.0)
    assert final == pytest.approx(truth, abs=1e-9)
    assert cov_final[0] < cov_held[0]  # the spread shrinks as it converges


def test_the_offset_moves_with_the_robot_while_converging():
    loc = LocalizationStandin(LocalizationConfig(initial_pose_hold=5.0))
    loc.set_initial_pose((1.0, 0.5, 0.0), (0.0, 0.0, 0.0), 0.0)
    moved = loc.estimate((10.0, 0.0, math.pi / 2), 1.0)[0]
    assert moved == pytest.approx(compose((10.0, 0.0, math.pi / 2), (1.0, 0.5, 0.0)))


def test_jump_is_kept_until_next_initial_pose():
    loc = LocalizationStandin()
    loc.add_jump(0.5, -0.2, 0.1)
    truth = (1.0, 1.0, 0.0)
    assert loc.estimate(truth, 5.0)[0] == pytest.approx((1.5, 0.8, 0.1))
    assert loc.estimate(truth, 500.0)[0] == pytest.approx((1.5, 0.8, 0.1))
    loc.set_initial_pose(truth, truth, 500.0)
    assert loc.estimate(truth, 501.0)[0] == pytest.approx(truth)


def test_the_simulators_fault_offset_jumps_by_its_changes_and_a_repeat_changes_nothing():
    loc = LocalizationStandin()
    truth = (1.0, 1.0, 0.0)
    assert loc.set_fault_offset(0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)  # the latched value at connection
    assert loc.set_fault_offset(0.5, -0.2, 0.1) == pytest.approx((0.5, -0.2, 0.1))
    assert loc.set_fault_offset(0.5, -0.2, 0.1) == pytest.approx((0.0, 0.0, 0.0))  # re-delivered
    assert loc.estimate(truth, 5.0)[0] == pytest.approx((1.5, 0.8, 0.1))
    loc.set_initial_pose(truth, truth, 6.0)  # an operator's pose ends the jump, the fault stays
    assert loc.estimate(truth, 7.0)[0] == pytest.approx(truth)
    assert loc.set_fault_offset(0.5, -0.2, 0.1) == pytest.approx((0.0, 0.0, 0.0))
    assert loc.estimate(truth, 8.0)[0] == pytest.approx(truth)
    assert loc.set_fault_offset(0.0, 0.0, 0.0) == pytest.approx((-0.5, 0.2, -0.1))  # the fault cleared
    assert loc.estimate(truth, 9.0)[0] == pytest.approx((0.5, 1.2, -0.1))


def test_the_start_pose_keeps_a_jump_an_operators_pose_ends():
    loc = LocalizationStandin()
    truth = (2.0, 0.0, 0.0)
    loc.set_fault_offset(0.3, 0.0, 0.0)
    loc.set_initial_pose(truth, truth, 0.0, clear_jump=False)
    assert loc.estimate(truth, 1.0)[0] == pytest.approx((2.3, 0.0, 0.0))
    loc.set_initial_pose(truth, truth, 2.0)
    assert loc.estimate(truth, 3.0)[0] == pytest.approx(truth)


def test_noise_has_the_configured_spread():
    loc = LocalizationStandin(LocalizationConfig(noise_xy=0.05, noise_yaw=0.02), seed=3)
    poses = np.array([loc.estimate((0.0, 0.0, 0.0), float(t))[0] for t in range(2000)])
    assert np.std(poses[:, 0]) == pytest.approx(0.05, rel=0.1)
    assert np.std(poses[:, 2]) == pytest.approx(0.02, rel=0.1)
    assert abs(np.mean(poses[:, 1])) < 0.01


def test_map_to_odom_composes_back_to_the_estimate():
    est, odom = (3.0, 2.0, 1.0), (0.5, -0.3, 0.2)
    m2o = LocalizationStandin.map_to_odom(est, odom)
    assert compose(m2o, odom) == pytest.approx(est)


def test_bad_localization_parameter_is_named():
    with pytest.raises(ValueError, match="convergence_time"):
        LocalizationConfig(convergence_time=0).validate()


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
