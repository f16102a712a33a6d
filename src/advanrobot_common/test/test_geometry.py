"""advanrobot_common.geometry: yaw <-> quaternion round trips, normalisation, degenerate quaternions."""
import math
from collections import namedtuple

import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from advanrobot_common.geometry import (
    planar_pose_from_transform,
    quaternion_from_yaw,
    yaw_from_quaternion,
    yaw_from_xyzw,
)

Q = namedtuple("Q", "x y z w")
Vec = namedtuple("Vec", "x y z")
Transform = namedtuple("Transform", "translation rotation")

yaws = st.floats(min_value=-math.pi + 1e-9, max_value=math.pi, allow_nan=False)


@given(yaws)
def test_round_trip(yaw):
    assert yaw_from_quaternion(Q(*quaternion_from_yaw(yaw))) == pytest.approx(yaw, abs=1e-9)


@given(yaws, st.floats(min_value=1e-3, max_value=1e3))
def test_scaled_quaternion_has_the_same_heading(yaw, scale):
    x, y, z, w = quaternion_from_yaw(yaw)
    assert yaw_from_xyzw(scale * x, scale * y, scale * z, scale * w) == pytest.approx(yaw, abs=1e-9)


def test_heading_of_a_tilted_rotation_matches_scipy_zyx_euler():
    rot = Rotation.from_euler("ZYX", [0.7, 0.2, -0.1])
    assert yaw_from_quaternion(Q(*rot.as_quat())) == pytest.approx(0.7, abs=1e-12)


@pytest.mark.parametrize("q", [Q(0, 0, 0, 0), Q(math.nan, 0, 0, 1), Q(0, 0, math.inf, 1)])
def test_degenerate_quaternion_has_no_heading(q):
    assert yaw_from_quaternion(q) is None
    assert yaw_from_quaternion(q, default=0.0) == 0.0


def test_quaternion_from_yaw_is_unit_and_about_z():
    x, y, z, w = quaternion_from_yaw(math.pi / 2)
    assert (x, y) == (0.0, 0.0)
    assert math.hypot(z, w) == pytest.approx(1.0)
    assert (z, w) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))


def test_planar_pose_from_transform():
    tf = Transform(Vec(1.5, -2.0, 0.3), Q(*quaternion_from_yaw(-1.0)))
    assert planar_pose_from_transform(tf) == pytest.approx((1.5, -2.0, -1.0))
    assert planar_pose_from_transform(Transform(Vec(1.0, 2.0, 0.0), Q(0, 0, 0, 0))) == (1.0, 2.0, 0.0)


def test_works_on_geometry_msgs():
    from geometry_msgs.msg import Quaternion

    assert yaw_from_quaternion(Quaternion(*quaternion_from_yaw(2.5))) == pytest.approx(2.5)
