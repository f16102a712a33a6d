"""The simulated operator of recognition runs: a route through a zone's aisles, and the steering along it.

During recognition a person drives the robot through every aisle of the zone with the control pad
(thesis §4.3.1); in the simulator this module plays that person. It knows the shop (the World), so it
plans its route from the racks of the zone, and it drives by looking at the robot (the pose it is
given), never by knowing the navigation stack. Simulation only: no node of ours imports it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from advanrobot_sim.costmap import Costmap, CostmapConfig
from advanrobot_sim.planner import PlanningError, plan_path
from advanrobot_sim.world import _points_in_polygon

LANE_CLEARANCE_M = 0.3  # a lane must leave this much room to each side of the robot centre (0.65 m aisles fit)


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


@dataclass(frozen=True)
class Lane:
    """A straight drive along an aisle, from `a` to `b` (world frame, metres)."""

    a: Tuple[float, float]
    b: Tuple[float, float]
    offset: float  # position across the racks (projection on their normal) [m]


def _zone_racks(world, zone):
    """Racks with a face inside the zone's area (all racks when the zone has no area)."""
    if not zone.area:
        return list(world.racks)
    out = []
    for rack in world.racks:
        nx, ny = -math.sin(rack.pose.yaw), math.cos(rack.pose.yaw)
        faces = [(rack.pose.x + s * nx * rack.depth / 2, rack.pose.y + s * ny * rack.depth / 2) for s in (-1, 1)]
        inside = _points_in_polygon(np.array([f[0] for f in faces]), np.array([f[1] for f in faces]), zone.area)
        if inside.any():
            out.append(rack)
    return out


def zone_lanes(world, zone_name, clearance_m=LANE_CLEARANCE_M, sample_m=0.1):
    """The aisles of a zone as lanes: midlines between neighbouring parallel racks, and along outer faces.

    A lane is kept where its midline is inside the zone's area and the robot fits (World.is_free with
    `clearance_m`); its ends are clipped to the longest free stretch.
    """
    zone = world.zone(zone_name)
    racks = _zone_racks(world, zone)
    lanes = []
    groups = {}
    for rack in racks:
        groups.setdefault(round(rack.pose.yaw % math.pi, 2), []).append(rack)
    for yaw, group in groups.items():
        ux, uy = math.cos(yaw), math.sin(yaw)
        nx, ny = -uy, ux
        group.sort(key=lambda r: r.pose.x * nx + r.pose.y * ny)
        centres = [r.pose.x * nx + r.pose.y * ny for r in group]
        spans = [(c - r.depth / 2, c + r.depth / 2) for c, r in zip(centres, group)]
        candidates = []
        for (_lo0, hi0), (lo1, _hi1), r0, r1 in zip(spans, spans[1:], group, group[1:]):
            if lo1 - hi0 >= 2 * clearance_m:
                candidates.append(((hi0 + lo1) / 2, [r0, r1]))
        aisle = 2 * clearance_m + 0.2
        candidates.append((spans[0][0] - aisle / 2, [group[0]]))
        candidates.append((spans[-1][1] + aisle / 2, [group[-1]]))
        for offset, near in candidates:
            s_lo = min(r.pose.x * ux + r.pose.y * uy - r.length / 2 for r in near) - clearance_m
            s_hi = max(r.pose.x * ux + r.pose.y * uy + r.length / 2 for r in near) + clearance_m
            ss = np.arange(s_lo, s_hi + 1e-9, sample_m)
            xs, ys = ss * ux + offset * nx, ss * uy + offset * ny
            ok = np.array([world.is_free(x, y, clearance_m) for x, y in zip(xs, ys)])
            if zone.area:
                ok &= _points_in_polygon(xs, ys, zone.area)
            best = _longest_run(ok)
            if best is None or (best[1] - best[0]) * sample_m < 1.0:
                continue
            i, j = best
            lanes.append(Lane((float(xs[i]), float(ys[i])), (float(xs[j - 1]), float(ys[j - 1])), offset))
    return lanes


def _longest_run(mask):
    best, start = None, None
    for k, v in enumerate([*list(mask), False]):
        if v and start is None:
            start = k
        elif not v and start is not None:
            if best is None or k - start > best[1] - best[0]:
                best = (start, k)
            start = None
    return best


def _world_costmap(world):
    grid, origin = world.occupancy(resolution=0.05)
    config = CostmapConfig(robot_radius=0.25, inflation_radius=0.6)  # keeps the route in the aisle centres
    return Costmap(grid.astype(np.int16), 0.05, origin, config)


def connect(costmap, a, b, world=None, clearance_m=0.38):
    """Via-points from a to b that avoid racks: the A* path on the world's costmap, shortened where the
    straight line stays `clearance_m` clear of everything (so corners are not cut)."""
    try:
        path = plan_path(costmap, a, b)
    except PlanningError:
        return [b]
    if world is None:
        return [*path[1:-1:10], b]
    pts, i = [], 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not _clear(world, path[i], path[j], clearance_m):
            j -= 1
        pts.append(path[j])
        i = j
    pts[-1] = b
    return pts


def _clear(world, p, q, clearance_m, step_m=0.05):
    n = max(2, int(math.hypot(q[0] - p[0], q[1] - p[1]) / step_m) + 1)
    return all(world.is_free(p[0] + (q[0] - p[0]) * t, p[1] + (q[1] - p[1]) * t, clearance_m)
               for t in np.linspace(0.0, 1.0, n))


def zone_route(world, zone_name, start=None):
    """The operator's route through one zone: from its start through every lane (serpentine) to its end.

    Returns steps [x, y] and, last, [x, y, yaw] (face the next zone's marker at the end).
    """
    zone = world.zone(zone_name)
    here = (start[0], start[1]) if start else (zone.start.x, zone.start.y)
    lanes = zone_lanes(world, zone_name)
    costmap = _world_costmap(world)
    steps = []
    remaining = list(lanes)
    while remaining:
        # next lane: the one with an end nearest to where the operator stands
        def dist(lane, here=here):
            return min(math.hypot(lane.a[0] - here[0], lane.a[1] - here[1]),
                       math.hypot(lane.b[0] - here[0], lane.b[1] - here[1]))
        lane = min(remaining, key=dist)
        remaining.remove(lane)
        a, b = lane.a, lane.b
        if math.hypot(b[0] - here[0], b[1] - here[1]) < math.hypot(a[0] - here[0], a[1] - here[1]):
            a, b = b, a
        steps += [list(p) for p in connect(costmap, here, a, world)]
        steps.append(list(b))
        here = b
    end = (zone.end.x, zone.end.y)
    steps += [list(p) for p in connect(costmap, here, end, world)]
    steps[-1] = [zone.end.x, zone.end.y, zone.end.yaw]
    return steps


def route_between(world, a, b):
    """A collision-free route from pose a to pose b ([x, y, yaw]), ending with b's heading."""
    steps = [list(p) for p in connect(_world_costmap(world), (a[0], a[1]), (b[0], b[1]), world)]
    steps[-1] = [b[0], b[1], b[2]]
    return steps


@dataclass(frozen=True)
class SteeringConfig:
    linear_mps: float = 0.3        # cruise speed of the person with the control pad [m/s]
    angular_rps: float = 0.8       # [rad/s]
    xy_tolerance_m: float = 0.08
    yaw_tolerance_rad: float = 0.05
    turn_first_rad: float = 0.15   # heading error above which the operator turns on the spot first


def steer(pose, step, config=SteeringConfig()):  # noqa: B008 - frozen dataclass, immutable default
    """(linear [m/s], angular [rad/s], done) towards one route step from pose (x, y, yaw).

    The speed falls with the distance left so that the lag of the pose under a fast sim clock cannot
    make the robot overshoot far; a target just behind (an overshoot) is backed onto.
    """
    x, y, yaw = pose
    tx, ty = step[0], step[1]
    dist = math.hypot(tx - x, ty - y)
    if dist > config.xy_tolerance_m:
        err = _wrap(math.atan2(ty - y, tx - x) - yaw)
        speed = max(0.04, min(config.linear_mps, 0.8 * dist))
        w = config.angular_rps
        if dist < 0.3 and abs(err) > math.pi / 2:
            return -speed, max(-w, min(w, 2.0 * _wrap(err - math.pi))), False
        angular = max(-w, min(w, 2.0 * err))
        if abs(err) > config.turn_first_rad:
            return 0.0, angular, False
        return speed, angular, False
    if len(step) == 3:
        err = _wrap(step[2] - yaw)
        if abs(err) > config.yaw_tolerance_rad:
            return 0.0, math.copysign(max(0.1, min(config.angular_rps, 1.5 * abs(err))), err), False
    return 0.0, 0.0, True
