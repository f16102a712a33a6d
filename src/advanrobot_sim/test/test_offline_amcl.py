"""The amcl stand-in's error model offline (bench bags): map→odom held between amcl's updates, an error of the
model's size while the robot drives, none with noise_scale 0, the same run for the same seed."""
import math

import numpy as np
import pytest

from advanrobot_sim.localization_standin import LocalizationConfig, OfflineAmcl, on_free_cell
from advanrobot_sim.map_io import map_from_world
from advanrobot_sim.mock import rack_room_world
from advanrobot_sim.se2 import compose, inverse

ODOM_IN_MAP = (0.3, -0.1, 0.02)


def _drive(noise_scale, seed=3, n=600):
    """A straight drive along rack_room's free corridor, y = 4.3 m, 0.01 m per scan; the estimate's errors."""
    occ = map_from_world(rack_room_world())
    amcl = OfflineAmcl(occ, LocalizationConfig(noise_scale=noise_scale), seed=seed)
    errors, m2os = [], []
    for k in range(n):
        truth = (1.0 + 0.01 * k, 4.3, 0.0)
        assert on_free_cell(occ, truth)
        odom = compose(inverse(ODOM_IN_MAP), truth)
        m2o = amcl.map_to_odom(truth, odom)
        est = compose(m2o, odom)
        errors.append(math.hypot(est[0] - truth[0], est[1] - truth[1]))
        m2os.append(m2o)
    return np.array(errors), m2os


def test_the_estimate_errs_as_the_model_and_holds_between_updates():
    errors, m2os = _drive(1.0)
    assert 0.005 < errors.mean() < 0.3   # the model's size (0.08 m along, 0.025 m across; less near walls)
    changes = sum(1 for a, b in zip(m2os, m2os[1:]) if a != b)
    assert 40 <= changes <= 60   # 6 m at update_min_d 0.1 m: about one update per 0.1 m, held in between
    again, _ = _drive(1.0)
    assert np.array_equal(errors, again)   # seeded: the same run repeats


def test_noise_scale_zero_is_the_truth():
    errors, m2os = _drive(0.0)
    assert errors.max() == pytest.approx(0.0, abs=1e-9)
    assert m2os[-1] == pytest.approx(ODOM_IN_MAP, abs=1e-9)
