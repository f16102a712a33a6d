"""Base: speed and acceleration limits, command timeout, collision stop, exact odometry without noise."""
import math

import numpy as np
import pytest

from advanrobot_sim.base import CollisionChecker, DiffDriveBase, Odometry, OdometryNoise, integrate_pose
from advanrobot_sim.robot_model import BaseLimits

LIMITS = BaseLimits(radius=0.25, max_linear_speed=0.5, max_angular_speed=1.0, max_linear_accel=0.5,
                    max_angular_accel=1.5)
DT = 0.05


def drive(base, v, w, seconds, checker=None, t0=0.0):
    t = t0
    steps = []
    for _ in range(int(round(seconds / DT))):
        base.set_command(v, w, t)
        steps.append(base.step(t, DT, checker))
        t += DT
    return steps


def test_speed_is_clamped_to_the_limits():
    base = DiffDriveBase(LIMITS, 0, 0, 0)
    steps = drive(base, 3.0, -5.0, 4.0)
    assert steps[-1].linear == pytest.approx(0.5)
    assert steps[-1].angular == pytest.approx(-1.0)


def test_acceleration_is_limited():
    base = DiffDriveBase(LIMITS, 0, 0, 0)
    steps = drive(base, 0.5, 1.0, 0.5)
    accel = np.diff([0.0] + [s.linear for s in steps]) / DT
    alpha = np.diff([0.0] + [s.angular for s in steps]) / DT
    assert accel.max() == pytest.approx(0.5)
    assert alpha.max() == pytest.approx(1.5)
    assert steps[-1].linear == pytest.approx(0.25)  # 0.5 s at 0.5 m/s²


def test_base_brakes_after_the_command_timeout():
    base = DiffDriveBase(LIMITS, 0, 0, 0, cmd_timeout_s=0.5)
    drive(base, 0.5, 0.0, 2.0)
    t = 2.0
    speeds = []
    for _ in range(40):
        s = base.step(t, DT)
        speeds.append((t, s.linear, s.timed_out))
        t += DT
    before = [v for tt, v, _ in speeds if tt < 2.0 + 0.45]
    assert min(before) == pytest.approx(0.5)            # still going within the timeout
    assert speeds[-1][1] == 0.0 and speeds[-1][2]       # then braked to a stop at the decel limit


def test_collision_stops_the_base_before_a_wall():
    wall = np.array([[2.0, -5.0, 2.0, 5.0]])             # wall at x = 2 m
    checker = CollisionChecker(wall, LIMITS.radius)
    base = DiffDriveBase(LIMITS, 0, 0, 0)
    steps = drive(base, 0.5, 0.0, 10.0, checker)
    assert any(s.collided for s in steps)
    assert base.x <= 2.0 - LIMITS.radius + 1e-9
    assert base.x > 2.0 - LIMITS.radius - 0.03           # it got as close as one step allows
    assert base.collisions > 0
    # Turning in place is still allowed, and backing away from the wall works.
    drive(base, 0.0, 1.0, 1.0, checker, t0=10.0)
    assert base.yaw > 0.5
    base.teleport(base.x, base.y, math.pi)
    drive(base, 0.5, 0.0, 1.0, checker, t0=11.0)
    assert base.x < 2.0 - LIMITS.radius - 0.2


def test_base_inside_an_obstacle_can_back_out():
    box = np.array([[-1, -1, 1, -1], [1, -1, 1, 1], [1, 1, -1, 1], [-1, 1, -1, -1]], float)
    checker = CollisionChecker(box, LIMITS.radius)
    base = DiffDriveBase(LIMITS, 1.1, 0.0, 0.0)            # a box dropped onto the base: its edge x = 1 overlaps
    drive(base, 0.5, 0.0, 2.0, checker)                    # moving away reduces the overlap: allowed
    assert base.x > 1.5
    base.teleport(1.1, 0.0, math.pi)
    drive(base, 0.5, 0.0, 1.0, checker)                    # moving further in is not
    assert base.x == pytest.approx(1.1)


def test_odometry_without_noise_equals_the_true_motion():
    base = DiffDriveBase(LIMITS, 1.0, 2.0, 0.7)
    odom = Odometry(OdometryNoise(0, 0, 0), np.random.default_rng(0))
    t = 0.0
    for i in range(400):
        base.set_command(0.4 * math.sin(i / 50), 0.8 * math.cos(i / 30), t)
        s = base.step(t, DT)
        odom.step(s.linear, s.angular, DT)
        t += DT
    # truth = start ∘ odom
    c, s_ = math.cos(0.7), math.sin(0.7)
    assert 1.0 + c * odom.x - s_ * odom.y == pytest.approx(base.x, abs=1e-9)
    assert 2.0 + s_ * odom.x + c * odom.y == pytest.approx(base.y, abs=1e-9)
    assert math.remainder(0.7 + odom.yaw - base.yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_odometry_noise_drifts_and_is_reproducible():
    def run(seed):
        odom = Odometry(OdometryNoise(0.02, 0.02, 0.01), np.random.default_rng(seed))
        for _ in range(200):
            odom.step(0.5, 0.0, DT)
        return odom.x, odom.y, odom.yaw

    a, b, c = run(1), run(1), run(2)
    assert a == b and a != c
    assert abs(a[0] - 5.0) > 1e-4 or abs(a[1]) > 1e-4   # drifted from the exact 5 m straight line
    assert abs(a[0] - 5.0) < 0.5


def test_arc_integration_matches_a_circle():
    x, y, yaw = 0.0, 0.0, 0.0
    for _ in range(100):
        x, y, yaw = integrate_pose(x, y, yaw, 0.5, 0.5, 2 * math.pi / 100 / 0.5)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-9)    # a full circle of radius 1 m


def test_non_finite_commands_are_refused():
    base = DiffDriveBase(LIMITS, 0, 0, 0)
    assert not base.set_command(float("nan"), 0.0, 0.0)
    assert base.set_command(0.1, 0.0, 0.0)
