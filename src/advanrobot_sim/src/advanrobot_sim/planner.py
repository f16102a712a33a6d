"""Planners on a costmap: `global_planner_plan`, a port of global_planner's GlobalPlanner (move_base's
planner in the stand-in), and `plan_path`, an 8-connected A* (the demo operator's own route finder).

`global_planner_plan` follows ros-planning/navigation noetic-devel global_planner (planner_core.cpp,
astar.cpp, dijkstra.cpp, quadratic_calculator.cpp, grid_path.cpp, gradient_path.cpp) so that it plans
where GlobalPlanner plans and fails where it fails; see `global_planner_plan` for the details.

`plan_path`: the step cost is the travelled distance times (1 + cost_weight * cell_cost / 252), like the
"neutral cost plus cost factor" of navfn and global_planner: the robot keeps away from obstacles
when there is room, and still squeezes through a narrow aisle when there is none. Cells at or
above INSCRIBED (the robot would touch an obstacle) cannot be entered.
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from advanrobot_sim.costmap import INSCRIBED, LETHAL, MAX_NON_OBSTACLE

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


# ---------------------------------------------------------------------------------------- GlobalPlanner
POT_HIGH = 1.0e10      # global_planner's "not reached" potential
NO_INFORMATION = 255   # costmap_2d's unknown cell


@dataclass(frozen=True)
class GlobalPlannerConfig:
    """GlobalPlanner's parameters (~GlobalPlanner/<name>) that change where it plans; defaults are its own."""

    use_dijkstra: bool = True       # False: A*
    use_grid_path: bool = False     # False: gradient descent on the potential (GradientPath)
    use_quadratic: bool = True      # False: the simple potential (neighbour + cost)
    allow_unknown: bool = True      # plan through NO_INFORMATION cells
    lethal_cost: int = 253          # cells at or above cannot be entered
    neutral_cost: int = 50
    cost_factor: float = 3.0        # used by the Dijkstra expansion only (A* adds cost + neutral_cost)
    outline_map: bool = True        # the costmap's border cells are made lethal

    def validate(self):
        if not 1 <= self.lethal_cost <= 255:
            raise ValueError(f"parameter 'lethal_cost' must be within 1..255, got {self.lethal_cost}")
        if not 0 <= self.neutral_cost <= 255:
            raise ValueError(f"parameter 'neutral_cost' must be within 0..255, got {self.neutral_cost}")
        if self.cost_factor < 0:
            raise ValueError(f"parameter 'cost_factor' must not be negative, got {self.cost_factor}")
        return self


def _potential(pot, cost, n, nx, prev, quadratic):
    """PotentialCalculator / QuadraticCalculator::calculatePotential (prev < 0: the lowest neighbour)."""
    if not quadratic:
        if prev < 0:
            prev = min(pot[n - 1], pot[n + 1], pot[n - nx], pot[n + nx])
        return prev + cost
    left, right, up, down = pot[n - 1], pot[n + 1], pot[n - nx], pot[n + nx]
    tc = left if left < right else right
    ta = up if up < down else down
    hf = float(cost)
    dc = tc - ta
    if dc < 0:
        dc = -dc
        ta = tc
    if dc >= hf:
        return ta + hf
    x = dc / hf
    return ta + hf * (-0.2301 * x * x + 0.5307 * x + 0.7040)


def _expand(costs, nx, ny, start_i, goal_i, cfg):
    """AStarExpansion / (approximately) DijkstraExpansion::calculatePotentials -> (found, potential list)."""
    ns = nx * ny
    pot = [POT_HIGH] * ns
    pot[start_i] = 0.0
    lethal, neutral = cfg.lethal_cost, cfg.neutral_cost
    gx, gy = goal_i % nx, goal_i // nx
    unknown = cfg.allow_unknown
    queue = [(0.0, start_i)]
    cycles = 0
    while queue and cycles < 2 * ns:
        _, i = heapq.heappop(queue)
        if i == goal_i:
            return True, pot
        for j in (i + 1, i - 1, i + nx, i - nx):
            # border cells are skipped (lethal with outline_map; the C++ would read outside the array)
            if j < nx or j >= ns - nx or j % nx in (0, nx - 1):
                continue
            if pot[j] < POT_HIGH and not cfg.use_dijkstra:  # A* sets a potential once
                continue
            c = costs[j]
            if c >= lethal and not (unknown and c == NO_INFORMATION):
                continue
            if cfg.use_dijkstra:
                # Expander::getCost: scaled by cost_factor and capped below lethal
                step = c * cfg.cost_factor + neutral
                step = min(step, lethal - 1) if c < lethal - 1 or (unknown and c == NO_INFORMATION) else lethal
                new = _potential(pot, step, j, nx, pot[i], cfg.use_quadratic)
                if new < pot[j]:
                    pot[j] = new
                    heapq.heappush(queue, (new, j))
            else:
                # astar.cpp passes `costs[j] + neutral_cost` as an unsigned char: it wraps above 255
                pot[j] = _potential(pot, (c + neutral) % 256, j, nx, pot[i], cfg.use_quadratic)
                heapq.heappush(queue, (pot[j] + (abs(gx - j % nx) + abs(gy - j // nx)) * neutral, j))
        cycles += 1
    return False, pot


def _clear_endpoint(costs, pot, nx, ny, gx, gy, s, cfg):
    """Expander::clearEndpoint: potentials for the unreached cells of a (2s+1)² window round the goal."""
    goal_i = gx + nx * gy
    for i in range(-s, s + 1):
        for j in range(-s, s + 1):
            n = goal_i + i + nx * j
            if n < nx or n >= nx * ny - nx or pot[n] < POT_HIGH:
                continue
            # the cost reaches calculatePotential as an unsigned char
            pot[n] = _potential(pot, (costs[n] + cfg.neutral_cost) % 256, n, nx, -1.0, cfg.use_quadratic)


def _grid_path(pot, nx, ny, start, goal):
    """GridPath::getPath: from the goal, always to the lowest of the 8 neighbours."""
    cx, cy = goal
    start_i = int(start[0]) + nx * int(start[1])
    path = [(cx, cy)]
    ns = nx * ny
    c = 0
    while int(cx) + nx * int(cy) != start_i:
        min_val, min_x, min_y = 1e10, 0, 0
        for xd in (-1, 0, 1):
            for yd in (-1, 0, 1):
                if xd == 0 and yd == 0:
                    continue
                x, y = int(cx + xd), int(cy + yd)
                idx = x + nx * y
                if 0 <= idx < ns and pot[idx] < min_val:
                    min_val, min_x, min_y = pot[idx], x, y
        if min_x == 0 and min_y == 0:
            return None
        cx, cy = min_x, min_y
        path.append((cx, cy))
        c += 1
        if c > ns * 4:
            return None
    return path


def _gradient_path(pot, nx, ny, start, goal, lethal):
    """GradientPath::getPath: gradient descent on the potential, from the goal to the start."""
    ns = nx * ny
    gradx = [0.0] * ns
    grady = [0.0] * ns

    def grad_cell(n):
        if gradx[n] + grady[n] > 0.0:
            return
        if n < nx or n > ns - nx:
            return
        cv = pot[n]
        dx = dy = 0.0
        if cv >= POT_HIGH:
            if pot[n - 1] < POT_HIGH:
                dx = -lethal
            elif pot[n + 1] < POT_HIGH:
                dx = lethal
            if pot[n - nx] < POT_HIGH:
                dy = -lethal
            elif pot[n + nx] < POT_HIGH:
                dy = lethal
        else:
            if pot[n - 1] < POT_HIGH:
                dx += pot[n - 1] - cv
            if pot[n + 1] < POT_HIGH:
                dx += cv - pot[n + 1]
            if pot[n - nx] < POT_HIGH:
                dy += pot[n - nx] - cv
            if pot[n + nx] < POT_HIGH:
                dy += cv - pot[n + nx]
        norm = math.hypot(dx, dy)
        if norm > 0:
            gradx[n], grady[n] = dx / norm, dy / norm

    stc = int(goal[0]) + nx * int(goal[1])
    dx, dy = goal[0] - int(goal[0]), goal[1] - int(goal[1])
    path = []
    c = 0
    while c < ns * 4:
        c += 1
        px, py = stc % nx + dx, stc // nx + dy
        if abs(px - start[0]) < 0.5 and abs(py - start[1]) < 0.5:
            path.append((start[0], start[1]))
            return path
        if stc < nx or stc > ns - nx:
            return None  # "[PathCalc] Out of bounds"
        path.append((px, py))
        oscillation = len(path) > 2 and path[-1] == path[-3]
        up, down = stc + nx, stc - nx
        around = (stc, stc + 1, stc - 1, up, up + 1, up - 1, down, down + 1, down - 1)
        if oscillation or any(pot[k] >= POT_HIGH for k in around):
            # the C++ keeps the minimum in an int: POT_HIGH converts to INT_MIN on x86, so no neighbour wins
            minc, minp = stc, int(pot[stc]) if pot[stc] < 2 ** 31 else -2 ** 31
            for k in (down - 1, down, down + 1, stc - 1, stc + 1, up - 1, up, up + 1):
                if pot[k] < minp:
                    minp, minc = pot[k], k
            stc, dx, dy = minc, 0.0, 0.0
            if pot[stc] >= POT_HIGH:
                return None  # "[PathCalc] No path found, high potential"
        else:
            for k in (stc, stc + 1, up, up + 1):
                grad_cell(k)
            x1 = (1.0 - dx) * gradx[stc] + dx * gradx[stc + 1]
            x2 = (1.0 - dx) * gradx[up] + dx * gradx[up + 1]
            x = (1.0 - dy) * x1 + dy * x2
            y1 = (1.0 - dx) * grady[stc] + dx * grady[stc + 1]
            y2 = (1.0 - dx) * grady[up] + dx * grady[up + 1]
            y = (1.0 - dy) * y1 + dy * y2
            if x == 0.0 and y == 0.0:
                return None  # "[PathCalc] Zero gradient"
            ss = 0.5 / math.hypot(x, y)
            dx += x * ss
            dy += y * ss
            if dx > 1.0:
                stc += 1
                dx -= 1.0
            if dx < -1.0:
                stc -= 1
                dx += 1.0
            if dy > 1.0:
                stc += nx
                dy -= 1.0
            if dy < -1.0:
                stc -= nx
                dy += 1.0
    return None


def global_planner_plan(costmap, start_xy, goal_xy, config=None, unknown=None):
    """GlobalPlanner::makePlan on `costmap` -> [(x, y), ...] world points from start to goal.

    As the real planner: the start and goal must lie on the costmap; the start cell is cleared (the
    robot is there), the border is made lethal (`outline_map`), the potential is spread from the
    start over cells below `lethal_cost` (inscribed and lethal cells and, unless `allow_unknown`,
    unknown ones are never entered, so a goal in them, or a robot whose every neighbour is inscribed,
    has no plan); the path is read back from the goal on the grid (`use_grid_path`) or by gradient
    descent, which on A*'s partial potential often fails ("Failed to get a plan from potential").
    `unknown`: boolean grid of NO_INFORMATION cells (None: the costmap has none). Raises PlanningError.
    """
    cfg = (config or GlobalPlannerConfig()).validate()
    cost = np.array(costmap.cost(), dtype=np.uint8)
    if unknown is not None:
        cost[np.asarray(unknown) & (cost < INSCRIBED)] = NO_INFORMATION
    ny, nx = cost.shape
    res = costmap.resolution
    ox, oy = costmap.origin_xy
    # GlobalPlanner::worldToMap (not old_navfn_behavior): cell coordinates with a -0.5 offset
    sx, sy = (start_xy[0] - ox) / res - 0.5, (start_xy[1] - oy) / res - 0.5
    gx, gy = (goal_xy[0] - ox) / res - 0.5, (goal_xy[1] - oy) / res - 0.5
    sr, sc = costmap.world_to_cell(*start_xy)
    gr, gc = costmap.world_to_cell(*goal_xy)
    if not costmap.in_bounds(sr, sc):
        raise PlanningError("The robot's start position is off the global costmap. Planning will always fail, "
                            "are you sure the robot has been properly localized?", "off_map")
    if not costmap.in_bounds(gr, gc):
        raise PlanningError("The goal sent to the global planner is off the global costmap. Planning will always "
                            "fail to this goal.", "off_map")
    cost[int(sr), int(sc)] = 0  # clearRobotCell
    if cfg.outline_map:
        cost[0, :] = cost[-1, :] = cost[:, 0] = cost[:, -1] = LETHAL
    flat = cost.ravel().tolist()
    start_i = int(sx) + nx * int(sy)
    goal_i = int(gx) + nx * int(gy)
    if not (0 <= start_i < nx * ny and 0 <= goal_i < nx * ny):
        raise PlanningError("Failed to get a plan.", "no_path")
    found, pot = _expand(flat, nx, ny, start_i, goal_i, cfg)
    _clear_endpoint(flat, pot, nx, ny, int(gc), int(gr), 2, cfg)
    if not found:
        reason = "goal_blocked" if flat[goal_i] >= cfg.lethal_cost else "no_path"
        raise PlanningError("Failed to get a plan.", reason)
    if cfg.use_grid_path:
        cells = _grid_path(pot, nx, ny, (sx, sy), (gx, gy))
    else:
        cells = _gradient_path(pot, nx, ny, (sx, sy), (gx, gy), cfg.lethal_cost)
    if not cells:
        raise PlanningError("Failed to get a plan from potential when a legal potential was found. "
                            "This shouldn't happen.", "no_path_from_potential")
    # GlobalPlanner::mapToWorld, start first; the goal pose itself is appended, as makePlan does
    points = [(ox + (x + 0.5) * res, oy + (y + 0.5) * res) for x, y in reversed(cells)]
    points.append((float(goal_xy[0]), float(goal_xy[1])))
    return points
