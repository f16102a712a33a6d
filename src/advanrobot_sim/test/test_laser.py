"""Laser: a scan in a known box matches the geometry within the noise; out of range is +inf (REP 117)."""
import math

import numpy as np
import pytest

from advanrobot_sim.laser import LaserConfig, LaserScanner

BOX = np.array([[-2, -1, 3, -1], [3, -1, 3, 1], [3, 1, -2, 1], [-2, 1, -2, -1]], float)  # 5 m x 2 m room


def expected_box_range(x, y, yaw, angle):
    """Analytic range from (x, y) inside the axis-aligned BOX along world direction yaw + angle."""
    a = yaw + angle
    dx, dy = math.cos(a), math.sin(a)
    ts = []
    if dx > 1e-12:
        ts.append((3 - x) / dx)
    if dx < -1e-12:
        ts.append((-2 - x) / dx)
    if dy > 1e-12:
        ts.append((1 - y) / dy)
    if dy < -1e-12:
        ts.append((-1 - y) / dy)
    return min(ts)


def test_hokuyo_like_geometry():
    cfg = LaserConfig()
    assert cfg.n_beams == 1081
    assert math.degrees(cfg.angle_max_rad - cfg.angle_min_rad) == pytest.approx(270.0)
    assert cfg.rate_hz == 40.0


@pytest.mark.parametrize("pose", [(0.0, 0.0, 0.0), (1.3, -0.4, 0.8), (-1.0, 0.5, -2.5)])
def test_scan_in_a_box_matches_the_geometry(pose):
    cfg = LaserConfig(noise_std_m=0.01)
    scanner = LaserScanner(cfg, BOX, np.random.default_rng(3))
    ranges = scanner.scan(*pose)
    angles = cfg.angle_min_rad + np.arange(cfg.n_beams) * cfg.angle_increment_rad
    expected = np.array([expected_box_range(*pose, a) for a in angles])
    err = ranges - expected
    assert np.isfinite(ranges).all()
    assert np.abs(err).max() < 6 * 0.01          # within 6 sigma of the noise
    assert abs(err.mean()) < 0.002                # unbiased
    assert 0.007 < err.std() < 0.013              # and the noise is really there


def test_exact_without_noise_and_inf_beyond_range():
    cfg = LaserConfig(noise_std_m=0.0, range_max_m=2.5)
    scanner = LaserScanner(cfg, BOX, np.random.default_rng(0))
    ranges = scanner.scan(0.0, 0.0, 0.0)
    mid = cfg.n_beams // 2                          # straight ahead: the wall at x = 3 is beyond 2.5 m
    assert ranges[mid] == np.inf
    left = int(round((math.pi / 2 - cfg.angle_min_rad) / cfg.angle_increment_rad))
    assert ranges[left] == pytest.approx(1.0, abs=1e-6)


def test_no_segments_gives_no_returns():
    scanner = LaserScanner(LaserConfig(), np.zeros((0, 4)), np.random.default_rng(0))
    assert np.isinf(scanner.scan(0, 0, 0)).all()


def test_far_segments_are_culled_but_near_ones_kept():
    far = np.array([[50, -1, 50, 1]], float)
    scanner = LaserScanner(LaserConfig(noise_std_m=0.0), np.vstack([BOX, far]), np.random.default_rng(0))
    assert len(scanner._visible_segments(0.0, 0.0)) == 4
    # A long segment whose midpoint is far but which passes close by is kept.
    long_wall = np.array([[-30, 0.5, 30, 0.5]], float)
    scanner.set_segments(long_wall)
    r = scanner.scan(0.0, 0.0, 0.0)
    left = int(round((math.pi / 2 - LaserConfig().angle_min_rad) / LaserConfig().angle_increment_rad))
    assert r[left] == pytest.approx(0.5, abs=1e-6)
