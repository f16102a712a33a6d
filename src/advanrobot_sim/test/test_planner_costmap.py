"""A* on the inflated costmap: shortest way round a rack, refusal of blocked goals, clearance."""
import math

import numpy as np
import pytest

from advanrobot_sim.costmap import INSCRIBED, LETHAL, Costmap, CostmapConfig
from advanrobot_sim.map_io import map_from_world
from advanrobot_sim.mock import rack_room_world
from advanrobot_sim.planner import PlanningError, astar, path_length, plan_path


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
