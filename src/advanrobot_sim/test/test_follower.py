"""Pure pursuit follower: limits hold, it converges on straight and curved paths and turns to the goal."""
import math

import numpy as np
import pytest

from advanrobot_sim.follower import DONE, FollowerConfig, PathFollower
from advanrobot_sim.mock import KinematicBase


def _drive(follower, start, dt=0.05, max_steps=3000, clearance_fn=None):
    base = KinematicBase(start)
    log = []
    for _ in range(max_steps):
        x, y, yaw = base.truth
        clearance = clearance_fn(x, y) if clearance_fn else math.inf
        v, w = follower.step(x, y, yaw, dt, clearance, (base.v, base.w))
        log.append((x, y, yaw, v, w))
        if follower.state == DONE:
            break
        base.v, base.w = v, w
        base.step(dt)
    return np.array(log)


def _check_limits(log, cfg, dt):
    # the last command is the stop on arrival, which move_base publishes at once too (zero Twist)
    log = log[:-1]
    v, w = log[:, 3], log[:, 4]
    assert v.max() <= cfg.max_vel_x + 1e-9 and v.min() >= 0
    assert np.abs(w).max() <= cfg.max_rot_vel + 1e-9
    assert np.abs(np.diff(v)).max() <= cfg.acc_lim_x * dt + 1e-9
    assert np.abs(np.diff(w)).max() <= cfg.acc_lim_theta * dt + 1e-9


def test_straight_path_reaches_goal_within_tolerances_and_limits():
    cfg = FollowerConfig(max_vel_x=0.3)
    path = [(x, 0.0) for x in np.linspace(0, 4, 81)]
    f = PathFollower(path, goal_yaw=math.pi / 2, config=cfg)
    log = _drive(f, (0.0, 0.0, 0.0))
    assert f.state == DONE
    x, y, yaw = log[-1, :3]
    assert math.hypot(x - 4, y) <= cfg.xy_goal_tolerance
    assert abs(yaw - math.pi / 2) <= cfg.yaw_goal_tolerance
    assert np.abs(log[:, 1]).max() < 0.05  # stays on the line
    _check_limits(log, cfg, 0.05)
    assert log[:, 3].max() == pytest.approx(0.3)  # reaches cruise speed


def test_curved_path_is_tracked_closely():
    cfg = FollowerConfig()
    t = np.linspace(0, math.pi, 200)
    path = np.column_stack([2 * np.sin(t), 2 - 2 * np.cos(t)])  # half circle of radius 2 m
    f = PathFollower(path, goal_yaw=math.pi, config=cfg)
    log = _drive(f, (0.0, 0.0, 0.0))
    assert f.state == DONE
    radial_err = np.abs(np.hypot(log[:, 0], log[:, 1] - 2) - 2)
    assert radial_err.max() < 0.1
    _check_limits(log, cfg, 0.05)


def test_turns_on_the_spot_when_the_path_is_behind():
    f = PathFollower([(0, 0), (-2, 0)], goal_yaw=math.pi)
    v, w = f.step(0.0, 0.0, 0.0, 0.05)
    assert v == 0.0 and w > 0


def test_slows_and_stops_near_an_obstacle_ahead():
    cfg = FollowerConfig()
    path = [(x, 0.0) for x in np.linspace(0, 4, 81)]
    f = PathFollower(path, 0.0, cfg)
    log = _drive(f, (0.0, 0.0, 0.0), max_steps=600, clearance_fn=lambda x, y: 2.0 - x)
    assert f.state != DONE
    assert log[-1, 0] < 2.0 - cfg.stop_distance + 0.02  # stopped short of the obstacle
    near = log[(2.0 - log[:, 0]) < 0.5]
    assert near[:, 3].max() < 0.6 * cfg.max_vel_x


def test_bad_follower_parameter_is_named():
    with pytest.raises(ValueError, match="max_vel_x"):
        FollowerConfig(max_vel_x=0).validate()


def test_goal_is_reached_only_once_the_robot_has_stopped():
    f = PathFollower([(0.0, 0.0), (0.05, 0.0)], goal_yaw=0.1)
    f.reset_velocity(0.0, 0.5)  # turning when the pose comes within the tolerances
    v, w = f.step(0.0, 0.0, 0.05, 0.1, measured_velocity=(0.0, 0.5))
    assert f.state != DONE and v == 0.0 and 0 <= w < 0.5  # brakes first
    for _ in range(10):
        v, w = f.step(0.0, 0.0, 0.05, 0.1, measured_velocity=(0.0, w))
    assert f.state == DONE and (v, w) == (0.0, 0.0)
