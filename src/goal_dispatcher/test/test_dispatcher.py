"""Unit tests of the dispatch bookkeeping: timeouts, passed flags, skips, pause/resume, ETA, cleaning."""
import dataclasses
import math

import pytest

from goal_dispatcher.dispatcher import (
    BadWaypointsError,
    CancelGoal,
    ConfigError,
    DispatcherConfig,
    Finished,
    GoalOutcome,
    SendGoal,
    Status,
    Waypoint,
    WaypointDispatch,
    clean_waypoints,
    waypoint_timeout_s,
)

CFG = DispatcherConfig(timeout_factor=2.0, average_speed_mps=0.5, timeout_margin_s=5.0, passed_radius_m=0.3)


def make(points, cfg=CFG, robot_xy=(0.0, 0.0), paused=False, now=0.0):
    cleaned = clean_waypoints([Waypoint(x, y, 0.0) for x, y in points], cfg.duplicate_tolerance_m,
                              cfg.duplicate_yaw_tolerance_rad)
    d = WaypointDispatch(cleaned, cfg)
    return d, d.start(now, paused=paused, robot_xy=robot_xy)


def sends(commands):
    return [c for c in commands if isinstance(c, SendGoal)]


def test_timeout_is_factor_times_distance_over_speed_plus_margin():
    assert waypoint_timeout_s(3.0, CFG) == pytest.approx(2.0 * 3.0 / 0.5 + 5.0)
    assert waypoint_timeout_s(0.0, CFG) == pytest.approx(5.0)
    d, cmds = make([(3.0, 4.0)])
    assert d.current_timeout_s == pytest.approx(2.0 * 5.0 / 0.5 + 5.0)  # distance from the robot pose


def test_config_refuses_bad_values_naming_the_parameter():
    with pytest.raises(ConfigError, match="average_speed_mps"):
        DispatcherConfig(average_speed_mps=0.0)
    with pytest.raises(ConfigError, match="timeout_margin_s"):
        DispatcherConfig(timeout_margin_s=-1.0)
    with pytest.raises(ConfigError, match="passed_radius_m"):
        DispatcherConfig(passed_radius_m=float("nan"))
    with pytest.raises(ConfigError, match="move_base_action"):
        DispatcherConfig(move_base_action="")
    for bad in (-0.1, math.pi + 0.01, float("inf")):
        with pytest.raises(ConfigError, match="passed_yaw_tolerance_rad"):
            DispatcherConfig(passed_yaw_tolerance_rad=bad)


def test_all_reached_in_order():
    d, cmds = make([(1, 0), (2, 0), (3, 0)])
    sent = [sends(cmds)[0]]
    for t in (1.0, 2.0, 3.0):
        cmds = d.on_goal_done(t, sent[-1].token, GoalOutcome.SUCCEEDED)
        sent += sends(cmds)
    assert [s.index for s in sent] == [0, 1, 2]
    assert isinstance(cmds[-1], Finished) and not cmds[-1].preempted
    s = d.summary(3.0)
    assert (s.total, s.reached, s.passed, s.skipped) == (3, 3, 0, 0)
    assert s.duration_s == pytest.approx(3.0)


def test_timeout_cancels_skips_and_goes_on():
    d, cmds = make([(1, 0), (2, 0)])
    first = sends(cmds)[0]
    limit = d.current_timeout_s
    assert d.on_tick(limit - 0.01) == []
    cmds = d.on_tick(limit)
    assert cmds[0] == CancelGoal(first.token)
    nxt = sends(cmds)[0]
    assert nxt.index == 1
    assert d.status(0) is Status.SKIPPED
    # the late PREEMPTED result of the cancelled goal is stale and ignored
    assert d.on_goal_done(limit + 0.1, first.token, GoalOutcome.PREEMPTED) == []
    assert d.status(1) is Status.ACTIVE
    d.on_goal_done(limit + 1, nxt.token, GoalOutcome.SUCCEEDED)
    s = d.summary(limit + 1)
    assert (s.skipped, s.skipped_indices, s.reached) == (1, [0], 1)
    assert "timeout" in s.message and "waypoint 0 skipped" in s.message


def test_aborted_goal_is_skipped():
    d, cmds = make([(1, 0), (2, 0)])
    cmds = d.on_goal_done(1.0, sends(cmds)[0].token, GoalOutcome.ABORTED)
    assert sends(cmds)[0].index == 1
    assert not any(isinstance(c, CancelGoal) for c in cmds)
    assert d.status(0) is Status.SKIPPED
    assert "aborted" in d.summary(1.0).message


def test_waypoint_passed_on_the_way_is_flagged_and_never_sent():
    # 0 → (3, 0) passes by waypoint 2 at (2, 0)
    d, cmds = make([(3, 0), (3, 3), (2, 0.1), (0, 3)])
    sent = sends(cmds)
    for x in (0.5, 1.0, 1.5, 2.0, 2.5):
        assert d.on_pose(x, x, 0.0) == []
    assert d.status(2) is Status.PASSED
    for t in (3.0, 6.0):
        sent += sends(d.on_goal_done(t, sent[-1].token, GoalOutcome.SUCCEEDED))
    assert [s.index for s in sent] == [0, 1, 3]
    cmds = d.on_goal_done(9.0, sent[-1].token, GoalOutcome.SUCCEEDED)
    assert isinstance(cmds[-1], Finished)
    s = d.summary(9.0)
    assert (s.reached, s.passed, s.passed_indices) == (3, 1, [2])


def _out_and_back(cfg=CFG):
    """Along y = 0 to x = 3 (heading 0) and back to x = 0 (heading pi): a dead-end aisle's route."""
    poses = [(1, 0, 0.0), (2, 0, 0.0), (3, 0, 0.0), (2, 0, math.pi), (1, 0, math.pi), (0, 0, math.pi)]
    cleaned = clean_waypoints([Waypoint(*p) for p in poses], cfg.duplicate_tolerance_m,
                              cfg.duplicate_yaw_tolerance_rad)
    d = WaypointDispatch(cleaned, cfg)
    return d, d.start(0.0, robot_xy=(0.0, 0.0), robot_yaw_rad=0.0)


def test_a_waypoint_of_the_way_back_is_not_passed_on_the_way_out():
    d, cmds = _out_and_back()
    sent = sends(cmds)
    for t, x in enumerate((0.5, 1.0, 1.5, 2.0, 2.5), start=1):
        d.on_pose(float(t), x, 0.0, 0.0)
    assert d.status(1) is Status.PASSED    # on the way out, heading its way
    assert [d.status(i) for i in (3, 4)] == [Status.PENDING, Status.PENDING]
    for t in (6.0, 7.0, 8.0):
        sent += sends(d.on_goal_done(t, sent[-1].token, GoalOutcome.SUCCEEDED))
    assert [s.index for s in sent] == [0, 2, 3, 4]
    d.on_pose(9.0, 1.05, 0.0, math.pi - 0.2)   # on the way back, heading back: the last one is near
    d.on_pose(9.5, 0.25, 0.0, math.pi - 0.2)
    cmds = d.on_goal_done(10.0, sent[-1].token, GoalOutcome.SUCCEEDED)
    assert isinstance(cmds[-1], Finished)
    s = d.summary(10.0)
    assert (s.reached, s.passed, s.passed_indices) == (4, 2, [1, 5])


def test_passed_yaw_tolerance_pi_or_no_heading_compares_the_position_only():
    for cfg, yaw in ((dataclasses.replace(CFG, passed_yaw_tolerance_rad=math.pi), 0.0), (CFG, None)):
        d, _cmds = _out_and_back(cfg)
        d.on_pose(1.0, 1.0, 0.0, yaw)
        d.on_pose(2.0, 2.0, 0.0, yaw)
        assert [d.status(i) for i in (3, 4)] == [Status.PASSED, Status.PASSED], (cfg, yaw)


def test_a_twist_at_a_waypoint_still_passes_it():
    # a stop and turn of +-0.7 rad is within the default pi / 2 of the heading of the route
    d, _cmds = make([(3, 0), (1, 0.1), (4, 0)])
    d.on_pose(1.0, 1.0, 0.0, -0.7)
    assert d.status(1) is Status.PASSED


def test_next_waypoint_already_within_radius_is_passed_at_once():
    d, cmds = make([(1, 0), (1.2, 0), (3, 0)])
    d.on_pose(1.0, 1.0, 0.0)
    cmds = d.on_goal_done(1.0, sends(cmds)[0].token, GoalOutcome.SUCCEEDED)
    assert sends(cmds)[0].index == 2
    assert d.status(1) is Status.PASSED


def test_pause_cancels_stops_the_clock_and_resume_resends_the_same_waypoint():
    d, cmds = make([(5, 0), (6, 0)])
    first = sends(cmds)[0]
    limit = d.current_timeout_s
    cmds = d.on_nav_state(2.0, paused=True)
    assert cmds == [CancelGoal(first.token)]
    assert d.paused
    assert d.on_tick(2.0 + 10 * limit) == []  # no timeout while paused
    assert d.on_goal_done(2.5, first.token, GoalOutcome.PREEMPTED) == []
    cmds = d.on_nav_state(12.0, paused=False)
    again = sends(cmds)[0]
    assert again.index == 0 and again.token != first.token
    # 2 s were used before the pause; the rest of the budget remains after it
    assert d.on_tick(12.0 + limit - 2.0 - 0.01) == []
    assert isinstance(d.on_tick(12.0 + limit - 2.0)[0], CancelGoal)
    s = d.summary(20.0)
    assert s.paused_time_s == pytest.approx(10.0)


def test_repeated_states_are_no_events():
    d, cmds = make([(5, 0)])
    assert d.on_nav_state(1.0, paused=False) == []
    assert len(d.on_nav_state(2.0, paused=True)) == 1
    assert d.on_nav_state(3.0, paused=True) == []


def test_waypoint_reached_while_paused_counts_as_passed_and_is_not_resent():
    d, cmds = make([(1, 0), (4, 0)])
    d.on_nav_state(1.0, paused=True)
    assert d.on_pose(2.0, 0.9, 0.0) == []  # the twist drifted the robot onto it
    assert d.status(0) is Status.PASSED
    cmds = d.on_nav_state(3.0, paused=False)
    assert [s.index for s in sends(cmds)] == [1]


def test_start_paused_sends_nothing_until_journey():
    d, cmds = make([(1, 0)], paused=True)
    assert cmds == []
    cmds = d.on_nav_state(4.0, paused=False)
    assert sends(cmds)[0].index == 0
    cmds = d.on_goal_done(6.0, sends(cmds)[0].token, GoalOutcome.SUCCEEDED)
    assert isinstance(cmds[-1], Finished)
    assert d.summary(6.0).paused_time_s == pytest.approx(4.0)


def test_preempt_cancels_and_sums_up():
    d, cmds = make([(1, 0), (2, 0), (3, 0)])
    cmds = d.on_goal_done(1.0, sends(cmds)[0].token, GoalOutcome.SUCCEEDED)
    token = sends(cmds)[0].token
    cmds = d.preempt(1.5)
    assert cmds == [CancelGoal(token), Finished(preempted=True)]
    s = d.summary(1.5)
    assert s.reached == 1 and "preempted with 2 waypoint(s) left" in s.message
    assert d.preempt(2.0) == []


def test_preempt_while_paused_has_nothing_to_cancel():
    d, _ = make([(1, 0)])
    d.on_nav_state(1.0, paused=True)
    assert d.preempt(2.0) == [Finished(preempted=True)]
    assert d.summary(3.0).paused_time_s == pytest.approx(1.0)


def test_eta_is_remaining_route_over_average_speed():
    d, cmds = make([(3, 4), (3, 0), (0, 0)], robot_xy=(3.0, 9.0))
    assert d.eta_s() == pytest.approx((5 + 4 + 3) / 0.5)
    d.on_pose(1.0, 3.0, 2.0)
    assert d.progress(1.0).eta_s == pytest.approx((2 + 4 + 3) / 0.5)
    d.on_goal_done(2.0, sends(cmds)[0].token, GoalOutcome.SUCCEEDED)
    p = d.progress(2.0)
    assert (p.index, p.reached, p.remaining) == (1, 1, 2)
    assert p.eta_s == pytest.approx((2 + 3) / 0.5)


def test_feedback_indices_and_summary_use_input_positions_after_cleaning():
    raw = [Waypoint(1, 0, 0), Waypoint(1.01, 0, 0.05), Waypoint(5, 0, 0)]
    cleaned = clean_waypoints(raw, 0.05, 0.1)
    assert cleaned.source_indices == [0, 2]
    d = WaypointDispatch(cleaned, CFG)
    cmds = d.start(0.0, robot_xy=(0, 0))
    cmds = d.on_goal_done(1.0, sends(cmds)[0].token, GoalOutcome.SUCCEEDED)
    assert d.progress(1.0).index == 2
    d.on_tick(1.0 + d.current_timeout_s)
    s = d.summary(100.0)
    assert s.skipped_indices == [2] and s.total == 2
    assert "dropped 1 consecutive duplicate(s) at input index(es) 1" in s.message


def test_cleaning_refuses_empty_and_non_finite_naming_the_index():
    with pytest.raises(BadWaypointsError, match="empty"):
        clean_waypoints([], 0.05, 0.1)
    with pytest.raises(BadWaypointsError, match="waypoint 1 "):
        clean_waypoints([Waypoint(0, 0, 0), Waypoint(math.nan, 0, 0)], 0.05, 0.1)
    with pytest.raises(BadWaypointsError, match="waypoint 0 "):
        clean_waypoints([Waypoint(0, math.inf, 0)], 0.05, 0.1)


def test_cleaning_keeps_turns_in_place_and_non_consecutive_repeats():
    raw = [Waypoint(0, 0, 0), Waypoint(0, 0, 1.5), Waypoint(2, 0, 0), Waypoint(0, 0, 0)]
    cleaned = clean_waypoints(raw, 0.05, 0.1)
    assert cleaned.waypoints == raw and cleaned.notes == []


def test_robot_pose_unknown_times_from_the_first_pose_that_comes():
    cleaned = clean_waypoints([Waypoint(3, 4, 0), Waypoint(3, 0, 0), Waypoint(3, -4, 0)], 0.05, 0.1)
    d = WaypointDispatch(cleaned, CFG)
    cmds = d.start(0.0, robot_xy=None)
    assert d.current_timeout_s == pytest.approx(5.0)  # margin only, until a pose is known
    d.on_pose(1.0, 0.0, 0.0)
    assert d.current_timeout_s == pytest.approx(2.0 * 5 / 0.5 + 5.0)
    d.on_pose(2.0, 3.0, 3.0)
    assert d.current_timeout_s == pytest.approx(2.0 * 5 / 0.5 + 5.0)  # set once, not moving with the robot
    d.on_goal_done(3.0, sends(cmds)[0].token, GoalOutcome.SUCCEEDED)
    assert d.current_timeout_s == pytest.approx(2.0 * 3 / 0.5 + 5.0)  # from the robot at (3, 3)


def test_previous_waypoint_times_the_leg_when_no_pose_ever_comes():
    cleaned = clean_waypoints([Waypoint(3, 4, 0), Waypoint(3, 0, 0)], 0.05, 0.1)
    d = WaypointDispatch(cleaned, CFG)
    cmds = d.start(0.0, robot_xy=None)
    d.on_goal_done(1.0, sends(cmds)[0].token, GoalOutcome.SUCCEEDED)
    assert d.current_timeout_s == pytest.approx(2.0 * 4 / 0.5 + 5.0)


def test_robot_already_at_the_first_waypoint_counts_it_passed():
    d, cmds = make([(0.1, 0.0), (2.0, 0.0)], robot_xy=(0.0, 0.0))
    assert [s.index for s in sends(cmds)] == [1]
    assert d.status(0) is Status.PASSED
    assert "passed on the way (not sent): 0" in d.summary(0.0).message
