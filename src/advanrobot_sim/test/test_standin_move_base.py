"""move_base stand-in logic driven in a closed loop with a kinematic base and a ray-cast laser."""
import math

import numpy as np
import pytest

from advanrobot_sim.costmap import CostmapConfig
from advanrobot_sim.map_io import map_from_world
from advanrobot_sim.mock import KinematicBase, rack_room_world, raycast
from advanrobot_sim.move_base_standin import ABORTED, ACTIVE, SUCCEEDED, MoveBaseConfig, MoveBaseCore
from advanrobot_sim.planner import GlobalPlannerConfig, PlanningError
from advanrobot_sim.se2 import compose

LASER = (0.18, 0.0, 0.0)
N_BEAMS = 271
FOV = math.radians(270)


def _run(core, world, start, goal, sim_s=120.0, dt=0.1):
    """Closed loop at the controller period; returns (result, truth pose, plans made, max speed)."""
    base = KinematicBase(start)
    segs = world.segments()
    res = core.start_goal(goal, 0.0)
    if res is not None:
        return res, base.truth, 0, 0.0
    plans, vmax = 0, 0.0
    t = 0.0
    while t < sim_s:
        lp = compose(base.truth, LASER)
        angles = -FOV / 2 + FOV / (N_BEAMS - 1) * np.arange(N_BEAMS)
        ranges = raycast(segs, lp[0], lp[1], lp[2] + angles, 10.0)
        core.on_scan(base.truth, lp, ranges, -FOV / 2, FOV / (N_BEAMS - 1), 10.0)
        res = core.step(base.truth, t, dt, (base.v, base.w))
        plans += res.new_plan is not None
        if res.status != ACTIVE:
            return res, base.truth, plans, vmax
        base.v, base.w = res.cmd
        vmax = max(vmax, res.cmd[0])
        base.step(dt)
        if not world.is_free(base.truth[0], base.truth[1], radius=0.2):
            raise AssertionError(f"collision at {base.truth}")
        t += dt
    raise AssertionError(f"no outcome after {sim_s} s; robot at {base.truth}")


FIELD_PLANNER = GlobalPlannerConfig(use_dijkstra=False, use_grid_path=True, allow_unknown=False)
FIELD_COSTMAP = CostmapConfig(robot_radius=0.25, footprint_padding=0.02, inflation_radius=0.55,
                              cost_scaling_factor=5.0)


def _core(world, planner=FIELD_PLANNER, **cfg):
    """The core with the planner and costmap values of config/nav_standins.yaml (the field's planner)."""
    core = MoveBaseCore(MoveBaseConfig(**cfg), FIELD_COSTMAP, planner_config=planner)
    core.set_map(map_from_world(world))
    return core


def test_reachable_goal_round_the_rack_succeeds_within_tolerance():
    world = rack_room_world()
    core = _core(world)
    res, (x, y, yaw), plans, vmax = _run(core, world, (1.0, 2.2, 0.0), (7.0, 2.2, math.pi / 2))
    assert res.status == SUCCEEDED, res.message
    assert math.hypot(x - 7.0, y - 2.2) <= core.follower_config.xy_goal_tolerance
    assert abs(yaw - math.pi / 2) <= core.follower_config.yaw_goal_tolerance
    assert plans >= 1
    assert vmax <= core.follower_config.max_vel_x + 1e-9


def _abort_time(core, robot, goal, plannable=True, dt=0.1, sim_s=60.0):
    """Steps a robot that stays at `robot`; returns (time of the outcome, result)."""
    core.start_goal(goal, 0.0, plannable=plannable)
    t = 0.0
    while t < sim_s:
        res = core.step(robot, t, dt)
        if res.status != ACTIVE:
            return t, res
        assert res.cmd == (0.0, 0.0), "the robot must not move without a plan"
        t += dt
    raise AssertionError("no outcome")


@pytest.mark.parametrize("goal, what", [((4.0, 2.2, 0.0), "inside the rack (lethal)"),
                                        ((3.5, 2.2, 0.0), "0.2 m from the rack (inscribed)"),
                                        ((40.0, 2.2, 0.0), "off the map")])
def test_goal_without_a_plan_is_aborted_after_patience_and_recoveries_like_move_base(goal, what):
    # move_base accepts every goal; GlobalPlanner finds no plan, and after planner_patience the two default
    # recoveries (conservative and aggressive reset) each get one more attempt before the abort
    core = _core(rack_room_world(), planner_patience=2.0)
    t, res = _abort_time(core, (1.0, 2.2, 0.0), goal)
    assert res.status == ABORTED, what
    assert res.message.startswith("Failed to find a valid plan. Even after executing recovery behaviors."), what
    assert 2.0 < t < 2.5, f"{what}: aborted at {t:.1f} s"


def test_without_recovery_behaviours_it_aborts_right_after_patience():
    core = _core(rack_room_world(), planner_patience=2.0, recovery_behavior_enabled=False)
    t, res = _abort_time(core, (1.0, 2.2, 0.0), (4.0, 2.2, 0.0))
    assert res.status == ABORTED and 2.0 < t < 2.2


def test_goal_in_a_frame_it_cannot_transform_is_aborted_after_patience():
    core = _core(rack_room_world(), planner_patience=2.0)
    t, res = _abort_time(core, (1.0, 2.2, 0.0), (7.0, 2.2, 0.0), plannable=False)
    assert res.status == ABORTED and "global frame" in res.message and t > 2.0


def test_robot_inside_inscribed_space_gets_no_plan():
    # GlobalPlanner only clears the robot's own cell: with every neighbour inscribed there is no way out
    core = _core(rack_room_world(), planner_patience=1.0)
    t, res = _abort_time(core, (3.55, 2.2, 0.0), (7.0, 2.2, 0.0))  # 0.15 m from the rack's face
    assert res.status == ABORTED and t > 1.0
    with pytest.raises(PlanningError):
        core.make_plan((3.55, 2.2), (7.0, 2.2))
    assert len(core.make_plan((3.2, 2.2), (7.0, 2.2))) > 2  # 0.5 m off the face it plans


def test_obstacle_missing_from_the_map_makes_it_replan_and_still_arrive():
    world = rack_room_world(with_obstacle=True)  # a box at (6, 4.2) that the static map does not show
    core = _core(world, planner_frequency=0.0)  # re-plans only because the path is blocked
    core.set_map(map_from_world(rack_room_world()))
    res, (x, y, _), plans, _ = _run(core, world, (1.0, 4.3, 0.0), (7.2, 4.3, 0.0))
    assert res.status == SUCCEEDED, res.message
    assert plans >= 2  # the first plan ran straight through the box
    assert math.hypot(x - 7.2, y - 4.3) <= core.follower_config.xy_goal_tolerance


def test_goal_walled_in_by_unmapped_obstacles_is_aborted_after_patience_and_recovery():
    data_world = rack_room_world()
    from advanrobot_sim.world import Obstacle, Pose2D
    # the rack's top end to the wall closed at x = 4 (above) and the gap below closed too
    data_world.obstacles.append(Obstacle("plug_top", Pose2D(4.0, 4.35, 0.0), (0.6, 1.3)))
    data_world.obstacles.append(Obstacle("plug_bottom", Pose2D(4.0, 0.35, 0.0), (0.6, 0.7)))
    core = _core(rack_room_world(), planner_patience=2.0)
    res, (x, _, _), _, _ = _run(core, data_world, (1.0, 2.2, 0.0), (7.0, 2.2, 0.0))
    assert res.status == ABORTED
    assert "Failed to find a valid plan" in res.message
    assert x < 3.8  # never got past the plugs


def test_oscillation_timeout_aborts():
    world = rack_room_world()
    core = _core(world, oscillation_timeout=2.0, oscillation_distance=0.5)
    core.start_goal((7.0, 2.2, 0.0), 0.0)
    for k in range(40):  # the base never moves
        res = core.step((1.0, 2.2, 0.0), 0.1 * k, 0.1)
        if res.status != ACTIVE:
            break
    assert res.status == ABORTED and "oscillation" in res.message


def test_bad_parameter_is_named():
    with pytest.raises(ValueError, match="planner_patience"):
        MoveBaseConfig(planner_patience=0).validate()


def test_library_aisle_is_driven_at_cruise_speed_and_a_shelf_goal_is_aborted():
    from advanrobot_sim.world import load_world

    world = load_world("library_aisle")  # aisle of 1.05 m between two racks (Table 5.2)
    core = _core(world)
    start, end = world.zones[0].start, world.zones[0].end
    res, (x, y, _), _, vmax = _run(core, world, start.as_list(), end.as_list(), sim_s=80.0)
    assert res.status == SUCCEEDED, res.message
    assert math.hypot(x - end.x, y - end.y) <= core.follower_config.xy_goal_tolerance
    assert vmax == pytest.approx(core.follower_config.max_vel_x)
    rack = world.racks[0]
    res, _, _, _ = _run(core, world, (x, y, 0.0), (rack.pose.x, rack.pose.y, 0.0))
    assert res.status == ABORTED
