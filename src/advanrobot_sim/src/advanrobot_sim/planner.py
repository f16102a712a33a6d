"""Global planner of the move_base stand-in: A* on an 8-connected costmap grid.

The step cost is the travelled distance times (1 + cost_weight * cell_cost / 252), like the
"neutral cost plus cost factor" of navfn and global_planner: the robot keeps away from obstacles
when there is room, and still squeezes through a narrow aisle when there is none. Cells at or
above INSCRIBED (the robot would touch an obstacle) cannot be entered.
"""
from __future__ import annotations

import heapq
import math

import numpy as np

from advanrobot_sim.costmap import INSCRIBED, MAX_NON_OBSTACLE

_SQRT2 = math.sqrt(2.0)
_MOVES = ((-1, -1, _SQRT2), (-1, 0, 1.0), (-1, 1, _SQRT2), (0, -1, 1.0),
          (0, 1, 1.0), (1, -1, _SQRT2), (1, 0, 1.0), (1, 1, _SQRT2))


class PlanningError(RuntimeError):
    """No plan: `reason` is 'start_blocked', 'goal_blocked', 'off_map' or 'no_path'."""

    def __init__(self, message, reason):
        super().__init__(message)
        self.reason = reason


def _octile(dr, dc):
    dr, dc = abs(dr), abs(dc)
    return (dr + dc) + (_SQRT2 - 2.0) * min(dr, dc)


def astar(cost, start, goal, cost_weight=3.0, max_expansions=2_000_000):
    """Shortest path of grid cells from `start` to `goal` ((row, col) tuples) on a uint8 cost grid.

    Returns a list of (row, col) including both ends. Raises PlanningError when there is none.
    """
    rows, cols = cost.shape
    for name, (r, c) in (("start", start), ("goal", goal)):
        if not (0 <= r < rows and 0 <= c < cols):
            raise PlanningError(f"{name} cell {(r, c)} is off the costmap ({rows} x {cols} cells)", "off_map")
    if cost[goal] >= INSCRIBED:
        raise PlanningError("the goal is inside an obstacle or closer to one than the robot radius", "goal_blocked")
    # traversal multiplier per cell; blocked cells are inf (the start cell is allowed: the robot is there)
    mult = 1.0 + cost_weight * cost.astype(float) / MAX_NON_OBSTACLE
    mult[cost >= INSCRIBED] = np.inf
    mult[start] = 1.0
    flat = mult.ravel().tolist()
    g_score = {start[0] * cols + start[1]: 0.0}
    came_from = {}
    goal_i = goal[0] * cols + goal[1]
    gr, gc = goal
    open_heap = [(_octile(start[0] - gr, start[1] - gc), 0.0, start[0] * cols + start[1])]
    closed = set()
    expansions = 0
    while open_heap:
        _f, g, i = heapq.heappop(open_heap)
        if i in closed:
            continue
        if i == goal_i:
            path = [i]
            while path[-1] in came_from:
                path.append(came_from[path[-1]])
            path.reverse()
            return [(p // cols, p % cols) for p in path]
        closed.add(i)
        expansions += 1
        if expansions > max_expansions:
            break
        r, c = divmod(i, cols)
        for dr, dc, step in _MOVES:
            nr, nc = r + dr, c + dc
            if nr < 0 or nr >= rows or nc < 0 or nc >= cols:
                continue
            j = nr * cols + nc
            m = flat[j]
            if m == math.inf or j in closed:
                continue
            # no corner cutting between two blocked cells
            if dr and dc and (flat[r * cols + nc] == math.inf and flat[nr * cols + c] == math.inf):
                continue
            ng = g + step * 0.5 * (m + flat[i])
            if ng < g_score.get(j, math.inf):
                g_score[j] = ng
                came_from[j] = i
                heapq.heappush(open_heap, (ng + _octile(nr - gr, nc - gc), ng, j))
    raise PlanningError("no path from the robot to the goal in the costmap", "no_path")


def plan_path(costmap, start_xy, goal_xy, cost_weight=3.0, start_escape_m=0.5):
    """World-frame path [(x, y), ...] from start to goal on a Costmap (first point = start, last = goal).

    If the start cell is blocked (the robot brushed an inflated obstacle, or localisation noise),
    the search starts from the nearest free cell within `start_escape_m`, as move_base's planners do
    by clearing the robot's footprint.
    """
    cost = costmap.cost()
    start = tuple(int(v) for v in costmap.world_to_cell(*start_xy))
    goal = tuple(int(v) for v in costmap.world_to_cell(*goal_xy))
    if not costmap.in_bounds(*goal):
        raise PlanningError(f"goal ({goal_xy[0]:.2f}, {goal_xy[1]:.2f}) is off the map", "off_map")
    if not costmap.in_bounds(*start):
        raise PlanningError(f"robot ({start_xy[0]:.2f}, {start_xy[1]:.2f}) is off the map", "off_map")
    if cost[start] >= INSCRIBED:
        start = _nearest_free(cost, start, int(math.ceil(start_escape_m / costmap.resolution)))
    cells = astar(cost, start, goal, cost_weight=cost_weight)
    rows = np.array([p[0] for p in cells])
    cols = np.array([p[1] for p in cells])
    xs, ys = costmap.cell_to_world(rows, cols)
    points = list(zip(xs.tolist(), ys.tolist()))
    points[0] = (float(start_xy[0]), float(start_xy[1]))
    points[-1] = (float(goal_xy[0]), float(goal_xy[1]))
    return points


def _nearest_free(cost, cell, radius_cells):
    r0, c0 = cell
    rs = slice(max(0, r0 - radius_cells), r0 + radius_cells + 1)
    cs = slice(max(0, c0 - radius_cells), c0 + radius_cells + 1)
    window = cost[rs, cs]
    rr, cc = np.nonzero(window < INSCRIBED)
    if len(rr) == 0:
        raise PlanningError("the robot is inside an obstacle and no free cell is near", "start_blocked")
    rr = rr + rs.start
    cc = cc + cs.start
    k = int(np.argmin((rr - r0) ** 2 + (cc - c0) ** 2))
    return int(rr[k]), int(cc[k])


def path_length(points):
    p = np.asarray(points, dtype=float)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0
