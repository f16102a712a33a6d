"""MapAligner: a map built in gmapping's frame (where the odometry started, turned) is laid back on the world from a
rough hint, as the amcl stand-in needs to give its truth in that map's frame; a wrong map or hint is refused."""
import math
import time

import numpy as np
import pytest

from advanrobot_sim.map_alignment import MapAligner, hint_from_initial_pose
from advanrobot_sim.map_io import map_from_world
from advanrobot_sim.mapping_standin import MapperConfig, OccupancyMapper
from advanrobot_sim.mock import rack_room_world, raycast
from advanrobot_sim.se2 import compose, inverse
from advanrobot_sim.world import load_world


def _map_in_frame(world, frame_in_world, poses):
    """What the gmapping stand-in builds from scans at world `poses` when its map frame lies at `frame_in_world`."""
    mapper = OccupancyMapper(MapperConfig(xmin=-12, ymin=-12, xmax=12, ymax=12, linear_update=0.0))
    angles = -2.356 + 4.712 / 540 * np.arange(541)
    for i, pose in enumerate(poses):
        ranges = raycast(world.segments(), pose[0], pose[1], angles + pose[2], 10.0)
        mapper.update(compose(inverse(frame_in_world), pose), angles, ranges, float(i), 0.02, 10.0)
    return mapper.to_map()


@pytest.mark.parametrize("world_name", ["rack_room", "demo_store"])
def test_a_map_in_gmappings_frame_is_found_from_a_rough_hint(world_name):
    world = rack_room_world() if world_name == "rack_room" else load_world("demo_store")
    start = (1.0, 2.5, 0.6) if world_name == "rack_room" else (0.6, 1.1, -0.5)
    poses = [(1.0, 2.5, 0.0), (4.0, 4.3, 0.0), (7.0, 2.5, math.pi), (4.0, 0.3, math.pi / 2)] \
        if world_name == "rack_room" else [(0.6, 1.1, 0.0), (4.35, 1.1, 0.0), (8.1, 2.7, math.pi), (0.6, 4.3, 0.0)]
    built = _map_in_frame(world, start, poses)
    aligner = MapAligner(world)
    began = time.monotonic()
    found, score = aligner.align(built, compose(start, (0.25, -0.2, 0.12)))   # off by 0.3 m and 7 degrees
    took = time.monotonic() - began
    assert found is not None, score
    assert math.dist(found[:2], start[:2]) < 0.04 and abs(found[2] - start[2]) < 0.01, (found, start)
    assert score < 0.05 and took < 3.0


def test_the_world_map_aligns_at_the_identity_and_a_wrong_hint_is_refused():
    world = rack_room_world()
    plan = map_from_world(world)
    aligner = MapAligner(world)
    found, _ = aligner.align(plan, (0.0, 0.0, 0.0))
    assert found == pytest.approx((0.0, 0.0, 0.0), abs=0.03)
    refused, score = aligner.align(plan, (2.0, 1.5, 1.2))   # far outside the search window
    assert refused is None and score > aligner.config.accept_m


def test_hint_from_an_initial_pose():
    frame = (3.0, 1.0, 0.5)
    truth = compose(frame, (2.0, 0.5, -0.2))
    assert hint_from_initial_pose(truth, (2.0, 0.5, -0.2)) == pytest.approx(frame)
