"""amcl and gmapping stand-ins: initial-pose convergence, jumps, noise; the mapping grid update."""
import math

import numpy as np
import pytest

from advanrobot_sim.localization_standin import LocalizationConfig, LocalizationStandin
from advanrobot_sim.map_io import agreement, map_from_world
from advanrobot_sim.mapping_standin import MapperConfig, OccupancyMapper
from advanrobot_sim.mock import rack_room_world, raycast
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


def _scan_from(world, pose, n=541, fov=4.71238898, range_max=10.0):
    angles = pose[2] - fov / 2 + fov / (n - 1) * np.arange(n)
    return raycast(world.segments(), pose[0], pose[1], angles, range_max), -fov / 2, fov / (n - 1), range_max


def test_mapping_grid_marks_hits_occupied_and_beams_free():
    world = rack_room_world()
    mapper = OccupancyMapper(MapperConfig(xmin=0, ymin=0, xmax=2, ymax=2))  # too small: must grow
    pose = (1.5, 2.2, 0.0)
    ranges, amin, ainc, rmax = _scan_from(world, pose)
    mapper.update(pose, pose, ranges, amin, ainc, rmax)
    m = mapper.to_map()
    r, c = m.world_to_cell(3.0, 2.2)   # between robot and rack: free
    assert m.grid[r, c] == 0
    r, c = m.world_to_cell(3.71, 2.2)  # the rack's face: occupied
    assert m.grid[r, c] == 100
    r, c = m.world_to_cell(5.0, 2.2)   # behind the rack: never seen
    assert m.grid[r, c] == -1
    assert m.origin[0] < 0 and m.width * m.resolution > 8  # grew to hold the room


def test_mapping_from_a_few_poses_agrees_with_the_world():
    world = rack_room_world()
    mapper = OccupancyMapper(MapperConfig(xmin=-0.5, ymin=-0.5, xmax=8.5, ymax=5.5))
    for pose in ((1.0, 2.5, 0.0), (4.0, 4.3, 0.0), (7.0, 2.5, math.pi), (4.0, 0.3, math.pi / 2)):
        assert mapper.wants_scan(pose)
        ranges, amin, ainc, rmax = _scan_from(world, pose)
        mapper.update(pose, pose, ranges, amin, ainc, rmax)
    assert not mapper.wants_scan((4.0, 0.35, math.pi / 2))
    built = mapper.to_map()
    truth = map_from_world(world, resolution=0.05, margin=0.5)
    assert built.grid.shape == truth.grid.shape
    known = built.grid >= 0
    assert known.mean() > 0.6
    assert agreement(built, truth) > 0.95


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
