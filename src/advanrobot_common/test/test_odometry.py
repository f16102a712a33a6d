"""advanrobot_common.odometry.Odometer: sums steps, skips relocalisation jumps and non-finite positions."""
import math

import pytest

from advanrobot_common.odometry import Odometer


def test_sums_the_steps_of_a_square():
    odo = Odometer()
    for x, y in [(0, 0), (0.5, 0), (1, 0), (1, 1), (0, 1), (0, 0)]:
        odo.update(x, y)
    assert odo.distance == pytest.approx(4.0)


def test_a_jump_above_max_step_moves_the_reference_without_distance():
    odo = Odometer(max_step_m=1.0)
    for x, y in [(0, 0), (0.5, 0), (10, 0), (10.5, 0)]:
        odo.update(x, y)
    assert odo.distance == pytest.approx(1.0)


def test_non_finite_positions_are_ignored():
    odo = Odometer()
    for x, y in [(0, 0), (math.nan, 0), (0.5, 0), (0.5, math.inf), (1.0, 0)]:
        odo.update(x, y)
    assert odo.distance == pytest.approx(1.0)


def test_reset_starts_again():
    odo = Odometer()
    odo.update(0, 0)
    odo.update(0.5, 0)
    odo.reset()
    odo.update(5, 5)
    odo.update(5, 5.25)
    assert odo.distance == pytest.approx(0.25)


@pytest.mark.parametrize("bad", [0, -1.0, math.nan, "1"])
def test_bad_max_step_is_refused_with_its_name(bad):
    with pytest.raises(ValueError, match="max_step_m"):
        Odometer(max_step_m=bad)
