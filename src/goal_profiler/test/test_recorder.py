"""Unit tests of the waypoint recorder: sampling by distance, angle and dwell; simplification; edits."""
import math

import numpy as np
import pytest

from goal_profiler.recorder import (
    ConfigError,
    EditError,
    Kind,
    ProfilerConfig,
    RecordedWaypoint,
    WaypointRecorder,
    simplify,
)

CFG = ProfilerConfig(min_distance_m=0.5, min_turn_rad=0.35, dwell_time_s=3.0, dwell_radius_m=0.1,
                     simplify_tolerance_m=0.15, max_spacing_m=3.0, min_motion_m=0.2)


def drive(recorder, points, t0=0.0, dt=0.2):
    """Feed (x, y, yaw) samples every dt seconds; returns the last time."""
    t = t0
    for x, y, yaw in points:
        recorder.add_sample(t, x, y, yaw)
        t += dt
    return t - dt


def straight(x0, y0, x1, y1, step=0.05):
    n = max(1, int(round(math.hypot(x1 - x0, y1 - y0) / step)))
    yaw = math.atan2(y1 - y0, x1 - x0)
    return [(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * i / n, yaw) for i in range(n + 1)]


def raw_kinds(recorder):
    return [w.kind for w in recorder._candidates]


def test_config_refuses_bad_values_naming_the_parameter():
    with pytest.raises(ConfigError, match="min_distance_m"):
        ProfilerConfig(min_distance_m=0)
    with pytest.raises(ConfigError, match="max_spacing_m"):
        ProfilerConfig(min_distance_m=2.0, max_spacing_m=1.0)
    with pytest.raises(ConfigError, match="robot_frame"):
        ProfilerConfig(robot_frame="")


def test_a_waypoint_every_min_distance_along_a_straight_line():
    r = WaypointRecorder(CFG)
    drive(r, straight(0, 0, 5, 0))
    r.finish()
    xs = [w.x for w in r._candidates]
    assert raw_kinds(r)[0] is Kind.START and raw_kinds(r)[-1] is Kind.END
    gaps = np.diff(xs)
    assert np.all(gaps >= 0.5 - 1e-9) and np.all(gaps <= 0.55 + 1e-9)
    assert r.distance_m == pytest.approx(5.0)
    # straight line: simplification keeps only start, end and what max spacing requires
    kept = r.waypoints()
    assert kept[0].kind is Kind.START and kept[-1].kind is Kind.END
    assert 3 <= len(kept) < len(xs)
    assert max(np.diff([w.x for w in kept])) <= 3.0


def test_a_turn_makes_a_protected_waypoint_with_its_heading():
    r = WaypointRecorder(CFG)
    t = drive(r, straight(0, 0, 0.3, 0))
    # turn in place by 90 degrees, little by little
    drive(r, [(0.3, 0.0, a) for a in np.linspace(0, math.pi / 2, 10)], t0=t + 0.2)
    turns = [w for w in r._candidates if w.kind is Kind.TURN]
    # turning on the spot gives one waypoint there, holding the final heading
    assert len(turns) == 1 and turns[0].protected
    assert abs(turns[0].yaw - math.pi / 2) < CFG.min_turn_rad  # the heading is tracked to within θ
    assert (turns[0].x, turns[0].y) == (0.3, 0.0)
    assert all(w.kind is not Kind.TURN or w in r.waypoints() for w in r._candidates)


def test_standing_still_longer_than_the_dwell_time_makes_one_dwell_point():
    r = WaypointRecorder(CFG)
    t = drive(r, straight(0, 0, 1.25, 0))
    # 5 s still with 2 cm of localisation jitter, then drive on
    jitter = [(1.25 + 0.02 * math.sin(i), 0.02 * math.cos(i), 0.0) for i in range(26)]
    t = drive(r, jitter, t0=t + 0.2)
    drive(r, straight(1.3, 0, 3, 0), t0=t + 0.2)
    r.finish()
    dwells = [w for w in r.waypoints() if w.kind is Kind.DWELL]
    assert len(dwells) == 1
    assert dwells[0].x == pytest.approx(1.25, abs=0.1)


def test_turning_where_the_robot_dwells_updates_the_dwell_heading():
    r = WaypointRecorder(CFG)
    t = drive(r, straight(0, 0, 1.0, 0))
    t = drive(r, [(1.0, 0.0, 0.0)] * 20, t0=t + 0.2)  # 4 s still: dwell
    drive(r, [(1.0, 0.0, a) for a in np.linspace(0, math.pi, 20)], t0=t + 0.2)
    at_spot = [w for w in r._candidates if math.hypot(w.x - 1.0, w.y) < 0.01]
    assert [w.kind for w in at_spot] == [Kind.DWELL]
    assert abs(at_spot[0].yaw - math.pi) < CFG.min_turn_rad  # the heading is tracked to within θ


def test_the_last_waypoint_takes_the_final_heading():
    r = WaypointRecorder(CFG)
    t = drive(r, straight(0, 0, 2.0, 0))
    drive(r, [(2.0, 0.0, a) for a in np.linspace(0, 3.0, 20)], t0=t + 0.2)
    r.finish()
    last = r.waypoints()[-1]
    assert (last.x, last.y) == (2.0, 0.0) and last.yaw == pytest.approx(3.0)
    assert sum(1 for w in r.waypoints() if math.hypot(w.x - 2.0, w.y) < 0.01) == 1


def test_a_short_stop_is_no_dwell():
    r = WaypointRecorder(CFG)
    t = drive(r, straight(0, 0, 1.0, 0))
    t = drive(r, [(1.0, 0.0, 0.0)] * 10, t0=t + 0.2)  # 2 s < 3 s
    drive(r, straight(1.0, 0, 2.0, 0), t0=t + 0.2)
    assert Kind.DWELL not in raw_kinds(r)


def test_dwell_at_the_start_marks_the_start_point_instead_of_adding_one():
    r = WaypointRecorder(CFG)
    t = drive(r, [(0.0, 0.0, 0.0)] * 20)
    drive(r, straight(0, 0, 2, 0), t0=t + 0.2)
    assert raw_kinds(r)[0] is Kind.DWELL
    assert raw_kinds(r).count(Kind.DWELL) == 1


def serpentine():
    """Three 8 m aisles joined by 1.5 m wide U-turns (arcs), sampled every 5 cm, heading along the motion."""
    xy = []
    for k in range(3):
        y = 1.5 * k
        x0, x1 = (0, 8) if k % 2 == 0 else (8, 0)
        xy += [(x, y) for x, y, _ in straight(x0, y, x1, y)[:-1]]
        if k < 2:
            sign = 1 if k % 2 == 0 else -1
            for a in np.linspace(-math.pi / 2, math.pi / 2, 30)[:-1]:
                xy.append((x1 + sign * 0.75 * math.cos(a), y + 0.75 + 0.75 * math.sin(a)))
    xy.append((8.0, 3.0))
    yaws = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(xy, xy[1:])]
    return [(x, y, yaw) for (x, y), yaw in zip(xy, [*yaws, yaws[-1]])]


def _distance_to_polyline(p, poly):
    best = math.inf
    for a, b in zip(poly, poly[1:]):
        seg = b - a
        u = np.clip(np.dot(p - a, seg) / max(np.dot(seg, seg), 1e-12), 0, 1)
        best = min(best, float(np.linalg.norm(p - (a + u * seg))))
    return best


def test_simplification_keeps_every_aisle_covered():
    r = WaypointRecorder(CFG)
    path = serpentine()
    drive(r, path)
    r.finish()
    kept = r.waypoints()
    assert len(kept) < len(r._candidates)
    poly = np.array([(w.x, w.y) for w in kept])
    # every recorded point is within the tolerance of the simplified route ...
    for w in r._candidates:
        assert _distance_to_polyline(np.array([w.x, w.y]), poly) <= CFG.simplify_tolerance_m + 1e-9
    # ... every driven sample is close to it (between samples, the route can only cut an arc by its sagitta) ...
    assert max(_distance_to_polyline(np.array(p[:2]), poly) for p in path[::5]) <= 0.25
    # ... no gap longer than the max spacing, protected points never dropped, order kept
    assert np.max(np.linalg.norm(np.diff(poly, axis=0), axis=1)) <= CFG.max_spacing_m + 1e-9
    assert all(w in kept for w in r._candidates if w.protected)
    order = [r._candidates.index(w) for w in kept]
    assert order == sorted(order)
    # each of the three aisles has waypoints along it
    for y in (0.0, 1.5, 3.0):
        assert sum(1 for w in kept if abs(w.y - y) < 0.05) >= 3


def test_simplify_keeps_protected_points_even_when_collinear():
    wps = [RecordedWaypoint(float(x), 0.0, 0.0, Kind.DISTANCE, False) for x in range(5)]
    wps[2] = RecordedWaypoint(2.0, 0.0, 0.0, Kind.DWELL, True)
    kept = simplify(wps, 0.1, 10.0)
    assert [w.x for w in kept] == [0.0, 2.0, 4.0]


def test_no_motion_is_detected_and_jitter_is_no_motion():
    r = WaypointRecorder(CFG)
    drive(r, [(0.01 * math.sin(i), 0.01 * math.cos(i), 0.0) for i in range(100)])
    assert r.samples == 100 and not r.has_motion()
    drive(r, straight(0, 0, 0.5, 0), t0=30.0)
    assert r.has_motion()


def test_repeated_or_backward_samples_are_ignored():
    r = WaypointRecorder(CFG)
    assert r.add_sample(1.0, 0, 0, 0)
    assert not r.add_sample(1.0, 5, 0, 0)
    assert not r.add_sample(0.5, 5, 0, 0)
    assert not r.add_sample(2.0, math.nan, 0, 0)
    assert r.samples == 1


def test_edits_add_and_drop_on_the_visible_list():
    r = WaypointRecorder(CFG)
    drive(r, straight(0, 0, 6, 0))
    before = r.waypoints()
    count = r.add(1, 0.5, 1.0, 0.3)
    assert count == len(before) + 1
    after = r.waypoints()
    assert (after[1].x, after[1].y, after[1].kind) == (0.5, 1.0, Kind.MANUAL)
    assert after[0] == RecordedWaypoint(before[0].x, before[0].y, before[0].yaw, before[0].kind, True)
    assert r.add(-1, 9.0, 9.0, 0.0) == count + 1 and r.waypoints()[-1].x == 9.0
    dropped = r.waypoints()[2]
    assert r.drop(2) == count
    assert dropped not in r.waypoints() and len(r.waypoints()) == count  # nothing reappears
    with pytest.raises(EditError, match="out of range"):
        r.drop(99)
    with pytest.raises(EditError, match="-1 to append"):
        r.add(99, 0, 0, 0)
    with pytest.raises(EditError, match="not finite"):
        r.add(0, math.nan, 0, 0)


def test_recording_goes_on_after_an_edit():
    r = WaypointRecorder(CFG)
    t = drive(r, straight(0, 0, 2, 0))
    r.add(-1, 2.0, 0.5, 0.0)
    drive(r, straight(2, 0, 6, 0), t0=t + 0.2)
    r.finish()
    kept = r.waypoints()
    assert any(w.kind is Kind.MANUAL for w in kept)
    assert kept[-1].kind is Kind.END and kept[-1].x == pytest.approx(6.0)
