"""The gmapping stand-in's logic against slam_gmapping's observable behaviour: the map frame (the odom frame at the
first used scan, not the world), the grid's extent and growth (32-cell patches, 10 m steps), which scans are used
and when the map is computed, and the cells (inf beams dropped, hits occupied, beams free)."""
import math

import numpy as np
import pytest

from advanrobot_sim.map_io import map_from_world
from advanrobot_sim.mapping_standin import GmappingFrame, GridGeometry, MapperConfig, OccupancyMapper
from advanrobot_sim.mock import rack_room_world, raycast
from advanrobot_sim.se2 import compose, inverse

N_BEAMS, FOV = 541, 4.71238898


def _scan(world, pose, range_max=10.0):
    angles = -FOV / 2 + FOV / (N_BEAMS - 1) * np.arange(N_BEAMS)
    return angles, raycast(world.segments(), pose[0], pose[1], angles + pose[2], range_max)


def test_first_grid_spans_xmin_to_xmax_in_whole_patches_like_gmapping():
    # 200 m / 0.05 = 4000 cells = 125 patches; 19.2 m / 0.05 = 384 (12 patches): rounded down to patches
    full = OccupancyMapper(MapperConfig())
    assert full.visits.shape == (4000, 4000) and full.origin_xy == pytest.approx((-100.0, -100.0))
    small = OccupancyMapper(MapperConfig(xmin=-10, ymin=-5, xmax=10, ymax=5))
    assert small.visits.shape == (192, 384) and small.origin_xy == pytest.approx((-10.0, -5.0))
    with pytest.raises(ValueError, match="32 cells"):
        MapperConfig(xmin=0, xmax=1, ymin=0, ymax=10).validate()


def test_grid_grows_ten_metres_past_the_scan_in_whole_patches():
    g = GridGeometry(-2.0, 2.0, 0.05)       # 80 cells -> 64 (2 patches), origin -2 (cell centres -2 .. 1.15)
    assert (g.cells, g.origin) == (64, pytest.approx(-2.0))
    assert g.grow(-1.0, 1.0) == (0, 0)
    before, after = g.grow(-1.0, 3.0)         # past the top: up to 3 + 10 m, rounded out to a patch
    assert before == 0 and after % 32 == 0 and g.origin + (g.cells - 1) * g.delta >= 13.0
    assert g.origin + (g.cells - 1 - 32) * g.delta < 13.0
    before, _ = g.grow(-2.5, 3.0)
    assert before % 32 == 0 and g.origin <= -12.5 < g.origin + 32 * g.delta


def test_cells_are_centred_on_origin_plus_i_delta_as_gmapping_rounds():
    g = GridGeometry(0.0, 3.2, 0.05)
    assert list(g.index([0.0, 0.024, 0.026, 0.05])) == [0, 0, 1, 1]


def test_map_frame_is_the_odom_frame_at_the_first_scan_not_the_world():
    frame = GmappingFrame()
    truth0, odom0 = (3.0, 2.0, 0.7), (0.0, 0.0, 0.0)   # the base started (odom origin) at (3, 2, 0.7) in the world
    assert frame.map_to_odom(truth0, odom0) == (0.0, 0.0, 0.0) and frame.robot_in_map(truth0) is None
    frame.fix(truth0, odom0)
    assert frame.robot_in_map(truth0) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    frame.fix((9.0, 9.0, 0.0), odom0)                 # fixed once
    assert frame.map_in_world == pytest.approx(truth0)
    # later, with drifted odometry: map->odom corrects it, map->base is the true pose seen from the start
    truth, odom = compose(truth0, (2.0, 0.5, 0.3)), (2.05, 0.45, 0.31)
    assert frame.robot_in_map(truth) == pytest.approx((2.0, 0.5, 0.3))
    assert compose(frame.map_to_odom(truth, odom), odom) == pytest.approx((2.0, 0.5, 0.3))
    # mapping started after the robot moved: the map frame is still where odometry started
    late = GmappingFrame()
    late.fix(compose(truth0, odom), odom)
    assert late.map_in_world == pytest.approx(compose(compose(truth0, odom), inverse(odom)))


def test_scans_used_after_linear_or_angular_update_and_maps_after_the_interval():
    mapper = OccupancyMapper(MapperConfig(xmin=-2, ymin=-2, xmax=2, ymax=2, linear_update=1.0,
                                          angular_update=0.5), map_update_interval=5.0)
    assert mapper.wants_scan((0.0, 0.0, 0.0), 0.0)          # the first scan
    mapper.update((0.0, 0.0, 0.0), [0.0], [1.0], 0.0, 0.02, 10.0)
    assert mapper.map_due(0.0)
    assert not mapper.wants_scan((0.6, 0.0, 0.0), 1.0)      # 0.6 m
    assert mapper.wants_scan((1.0, 0.0, 0.0), 2.0)          # 1.0 m summed over the scans received
    mapper.update((1.0, 0.0, 0.0), [0.0], [1.0], 2.0, 0.02, 10.0)
    assert not mapper.map_due(2.0)                          # within map_update_interval of the first map
    assert not mapper.wants_scan((1.0, 0.0, 0.3), 3.0)
    assert mapper.wants_scan((1.0, 0.0, 0.6), 6.0)          # 0.6 rad
    mapper.update((1.0, 0.0, 0.6), [0.0], [1.0], 6.0, 0.02, 10.0)
    assert mapper.map_due(6.0)
    assert not mapper.wants_scan((1.0, 0.0, 0.6), 60.0)     # standing still: no scan used, no new map


def test_temporal_update_uses_a_scan_after_that_long():
    mapper = OccupancyMapper(MapperConfig(xmin=-2, ymin=-2, xmax=2, ymax=2, temporal_update=3.0))
    assert mapper.wants_scan((0.0, 0.0, 0.0), 0.0)
    mapper.update((0.0, 0.0, 0.0), [0.0], [1.0], 0.0, 0.02, 10.0)
    assert not mapper.wants_scan((0.0, 0.0, 0.0), 2.0) and mapper.wants_scan((0.0, 0.0, 0.0), 3.5)


def test_hits_occupied_beams_free_behind_unknown_and_inf_beams_dropped():
    world = rack_room_world()
    mapper = OccupancyMapper(MapperConfig(xmin=0, ymin=0, xmax=2, ymax=2))  # too small: must grow
    pose = (1.5, 2.2, 0.0)
    angles, ranges = _scan(world, pose)
    mapper.update(pose, angles, ranges, 0.0, 0.02, 10.0)
    m = mapper.to_map()
    gx, gy = mapper.gx, mapper.gy
    assert m.grid[gy.index(2.2), gx.index(3.0)] == 0       # between robot and rack: free
    assert m.grid[gy.index(2.2), gx.index(3.71)] == 100    # the rack's face: occupied
    assert m.grid[gy.index(2.2), gx.index(5.0)] == -1      # behind the rack: never seen
    assert m.origin[0] <= 1.5 - 10.0 and m.width % 32 == 0 and m.height % 32 == 0
    # a beam with no return (+inf, as the simulator publishes) clears nothing, as gmapping drops it
    empty = OccupancyMapper(MapperConfig(xmin=-2, ymin=-2, xmax=2, ymax=2))
    empty.update((0.0, 0.0, 0.0), [0.0, 0.5], [math.inf, math.inf], 0.0, 0.02, 10.0)
    assert (empty.to_map().grid == -1).all()


def test_map_from_a_few_poses_agrees_with_the_world_at_gmapping_cell_centres():
    world = rack_room_world()
    mapper = OccupancyMapper(MapperConfig(xmin=-1.0, ymin=-1.0, xmax=9.0, ymax=6.0, linear_update=0.3))
    for i, pose in enumerate(((1.0, 2.5, 0.0), (4.0, 4.3, 0.0), (7.0, 2.5, math.pi), (4.0, 0.3, math.pi / 2))):
        assert mapper.wants_scan(pose, float(i))
        angles, ranges = _scan(world, pose)
        mapper.update(pose, angles, ranges, float(i), 0.02, 10.0)
    built = mapper.to_map()
    truth = map_from_world(world, resolution=0.01, margin=0.5)
    rows, cols = np.nonzero(built.grid >= 0)
    assert len(rows) > 0.6 * ((8 / 0.05) * (5 / 0.05))
    xs, ys = built.origin[0] + cols * built.resolution, built.origin[1] + rows * built.resolution
    tr, tc = truth.world_to_cell(xs, ys)
    inside = (tr >= 0) & (tr < truth.height) & (tc >= 0) & (tc < truth.width)
    agree = (built.grid[rows, cols][inside] >= 50) == (truth.grid[tr[inside], tc[inside]] >= 50)
    assert agree.mean() > 0.95
