"""A* on the inflated costmap: shortest way round a rack, refusal of blocked goals, clearance."""
import math

import numpy as np
import pytest

from advanrobot_sim.costmap import INSCRIBED, LETHAL, Costmap, CostmapConfig
from advanrobot_sim.map_io import map_from_world
from advanrobot_sim.mock import rack_room_world
from advanrobot_sim.planner import (
    GlobalPlannerConfig,
    PlanningError,
    astar,
    global_planner_plan,
    path_length,
    plan_path,
)


def _room_costmap(**cfg):
    m = map_from_world(rack_room_world(), resolution=0.05)
    return Costmap(m.grid, m.resolution, m.origin[:2], CostmapConfig(**cfg))


def test_astar_finds_the_octile_shortest_path_on_a_free_grid():
    cost = np.zeros((20, 20), dtype=np.uint8)
    cells = astar(cost, (0, 0), (5, 10), cost_weight=0.0)
    steps = np.diff(np.array(cells), axis=0)
    length = sum(math.hypot(*s) for s in steps)
    assert length == pytest.approx(5 * math.sqrt(2) + 5)


def test_path_goes_round_the_rack_on_the_short_side():
    cm = _room_costmap()
    path = plan_path(cm, (1.0, 2.2), (7.0, 2.2))
    # the rack spans y 0.7..3.7 at x 3.7..4.3; going over the top (y > 3.7) is shorter than below (y < 0.7)
    ys_at_rack = [y for x, y in path if 3.7 <= x <= 4.3]
    assert ys_at_rack and min(ys_at_rack) > 3.7
    # not much longer than the straight line plus the detour around the rack end with clearance
    detour = 2 * math.hypot(3.0, 3.7 + 0.4 - 2.2)
    assert path_length(path) < detour * 1.1
    assert path[0] == (1.0, 2.2) and path[-1] == (7.0, 2.2)


def test_inflation_keeps_the_path_at_least_robot_radius_from_obstacles():
    cm = _room_costmap(robot_radius=0.25)
    path = np.array(plan_path(cm, (1.0, 2.2), (7.0, 2.2)))
    world = rack_room_world()
    segs = world.segments()
    for x, y in path[1:-1]:
        d = _min_dist(segs, x, y)
        assert d >= 0.25, f"path point ({x:.2f}, {y:.2f}) only {d:.3f} m from an obstacle"


def _min_dist(segs, px, py):
    x0, y0, x1, y1 = segs.T
    dx, dy = x1 - x0, y1 - y0
    t = np.clip(((px - x0) * dx + (py - y0) * dy) / np.maximum(dx * dx + dy * dy, 1e-12), 0, 1)
    return float(np.hypot(x0 + t * dx - px, y0 + t * dy - py).min())


def test_goal_inside_the_rack_is_refused():
    cm = _room_costmap()
    with pytest.raises(PlanningError) as e:
        plan_path(cm, (1.0, 2.2), (4.0, 2.2))
    assert e.value.reason == "goal_blocked"
    assert cm.static_cost_at(4.0, 2.2)


def test_goal_off_the_map_is_refused():
    with pytest.raises(PlanningError) as e:
        plan_path(_room_costmap(), (1.0, 2.2), (40.0, 2.2))
    assert e.value.reason == "off_map"


def test_no_path_when_a_wall_closes_the_room():
    cm = _room_costmap()
    r, c = cm.world_to_cell(5.0, 0.0)
    cm.static_lethal[:, c:c + 2] = True
    cm._cost = None
    with pytest.raises(PlanningError) as e:
        plan_path(cm, (1.0, 2.2), (7.0, 2.2))
    assert e.value.reason == "no_path"


def test_costs_follow_costmap_2d_levels():
    cm = _room_costmap(robot_radius=0.25, inflation_radius=0.55)
    assert cm.cost_at(4.0, 2.2) == LETHAL
    assert cm.cost_at(4.3 + 0.2, 2.2) == INSCRIBED
    mid = cm.cost_at(4.3 + 0.4, 2.2)
    assert 0 < mid < INSCRIBED
    assert cm.cost_at(4.3 + 0.7, 2.2) == 0


def test_laser_marks_an_obstacle_and_ray_tracing_clears_it():
    cm = _room_costmap()
    angles = np.linspace(-0.5, 0.5, 101)
    ranges = np.full(101, 2.0)  # a wall of hits 2 m ahead of a laser at (1, 2.2) looking +x
    cm.update_scan(1.0, 2.2, 0.0, ranges, -0.5, angles[1] - angles[0], 10.0)
    assert cm.cost_at(3.0, 2.2) == LETHAL
    blocked = plan_path(cm, (1.0, 2.2), (2.0, 2.2))  # still reachable in front of the marks
    assert path_length(blocked) == pytest.approx(1.0, abs=0.1)
    cm.update_scan(1.0, 2.2, 0.0, np.full(101, np.inf), -0.5, angles[1] - angles[0], 10.0)
    assert cm.cost_at(3.0, 2.2) == 0  # cleared by beams that saw nothing up to raytrace_range


def test_bad_costmap_parameter_is_named():
    with pytest.raises(ValueError, match="inflation_radius"):
        CostmapConfig(robot_radius=0.3, inflation_radius=0.2).validate()


# ------------------------------------------------------------------ GlobalPlanner port (move_base's planner)
def _field_costmap(world_name="library_aisle"):
    """library_aisle's map with the field's costmap values (config/field/costmap_common.yaml)."""
    from advanrobot_sim.world import load_world

    m = map_from_world(load_world(world_name))
    return Costmap(m.grid, m.resolution, m.origin[:2], CostmapConfig(robot_radius=0.25, footprint_padding=0.02,
                                                                      inflation_radius=0.35, cost_scaling_factor=10.0))


A_STAR_GRID = GlobalPlannerConfig(use_dijkstra=False, use_grid_path=True)
A_STAR_GRADIENT = GlobalPlannerConfig(use_dijkstra=False, use_grid_path=False)


def test_global_planner_plans_down_the_aisle_from_start_to_goal():
    cm = _field_costmap()
    path = global_planner_plan(cm, (-0.8, 0.0), (5.8, 0.0), A_STAR_GRID)
    assert path[-1] == (5.8, 0.0) and math.hypot(path[0][0] + 0.8, path[0][1]) < 0.05
    assert all(cm.cost_at(x, y) < INSCRIBED for x, y in path[1:-1])


def test_gradient_path_on_a_star_potentials_fails_where_the_grid_path_does_not():
    # the known failure of GlobalPlanner with use_dijkstra: false and use_grid_path: false (issue 21): these
    # pairs of free cells of library_aisle were found by sampling; the grid path plans all of them
    cm = _field_costmap()
    for start, goal in (((-0.125, 1.675), (-0.975, 0.425)), ((-0.175, 0.025), (5.925, -1.225)),
                        ((-0.975, -1.575), (2.025, 1.575))):
        assert len(global_planner_plan(cm, start, goal, A_STAR_GRID)) > 2
        with pytest.raises(PlanningError) as e:
            global_planner_plan(cm, start, goal, A_STAR_GRADIENT)
        assert e.value.reason == "no_path_from_potential"
        assert "Failed to get a plan from potential" in str(e.value)


def test_global_planner_never_enters_inscribed_cells():
    cm = _room_costmap(robot_radius=0.25, footprint_padding=0.02)
    with pytest.raises(PlanningError) as e:  # 0.2 m from the rack's face: inscribed, not lethal
        global_planner_plan(cm, (1.0, 2.2), (3.5, 2.2), A_STAR_GRID)
    assert e.value.reason == "goal_blocked"
    with pytest.raises(PlanningError) as e:  # the robot 0.15 m from the face: every neighbour cell is inscribed
        global_planner_plan(cm, (3.55, 2.2), (7.0, 2.2), A_STAR_GRID)
    assert e.value.reason == "no_path"
    with pytest.raises(PlanningError) as e:
        global_planner_plan(cm, (1.0, 2.2), (40.0, 2.2), A_STAR_GRID)
    assert e.value.reason == "off_map" and "off the global costmap" in str(e.value)


def _wall_with_gap(gap_cells):
    """A 3 m x 3 m room of 0.05 m cells cut by a wall at x = 1.5 m with one gap of `gap_cells` cells."""
    grid = np.zeros((60, 60), dtype=np.int8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 100
    grid[:, 30] = 100
    grid[30 - gap_cells // 2:30 - gap_cells // 2 + gap_cells, 30] = 0
    return grid


@pytest.mark.parametrize("gap_cells, plans", [(9, False), (10, False), (11, True)])
def test_only_a_gap_wider_than_the_padded_robot_is_planned_through(gap_cells, plans):
    # inscribed radius 0.27 m: a cell is passable only when its centre is more than 0.27 m from every wall
    # cell's centre: a 0.50 m (10-cell) gap leaves none, a 0.55 m one leaves its middle cell (0.30 m from both)
    cm = Costmap(_wall_with_gap(gap_cells), 0.05, (0.0, 0.0), CostmapConfig(robot_radius=0.25, footprint_padding=0.02))
    if plans:
        assert len(global_planner_plan(cm, (0.7, 1.5), (2.3, 1.5), A_STAR_GRID)) > 2
    else:
        with pytest.raises(PlanningError):
            global_planner_plan(cm, (0.7, 1.5), (2.3, 1.5), A_STAR_GRID)


def test_global_planner_parameter_is_checked():
    with pytest.raises(ValueError, match="lethal_cost"):
        GlobalPlannerConfig(lethal_cost=0).validate()
