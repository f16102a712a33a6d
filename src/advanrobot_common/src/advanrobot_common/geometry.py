"""Planar geometry shared by the navigation packages: heading (yaw) <-> quaternion, planar poses.

The robot moves on the floor (REP 103: x forward, y left, z up; metres, radians), so every pose the
packages exchange is (x, y, yaw). The functions take any object with the attributes of a
geometry_msgs quaternion or transform (`x`, `y`, `z`, `w`; `translation`, `rotation`), so messages,
named tuples and test doubles all work, and they return plain floats: this module imports no ROS
package, and the conversions modules wrap the results into messages where they need one.
"""
import math

_MIN_NORM = 1e-9


def yaw_from_xyzw(x, y, z, w, default=None):
    """Heading [rad, (-pi, pi]] of the quaternion (x, y, z, w): the rotation about z of its ZYX Euler angles.

    The quaternion is normalised first, so a slightly denormalised one (float32 round trips, hand-written
    YAML) gives the same heading. A zero or non-finite quaternion has no heading: `default` is returned
    (None unless given), so that callers decide whether "unset" means 0 or is an error.
    """
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or norm < _MIN_NORM:
        return default
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_from_quaternion(q, default=None):
    """Heading [rad] of a quaternion-like object (`q.x`, `q.y`, `q.z`, `q.w`); `default` when it has none."""
    return yaw_from_xyzw(q.x, q.y, q.z, q.w, default=default)


def quaternion_from_yaw(yaw):
    """(x, y, z, w) of the rotation by `yaw` [rad] about z, unit norm, w >= 0 for |yaw| <= pi."""
    half = 0.5 * yaw
    return 0.0, 0.0, math.sin(half), math.cos(half)


def planar_pose_from_transform(transform, default_yaw=0.0):
    """(x [m], y [m], yaw [rad]) of a transform-like object (`translation`, `rotation`), e.g. map -> base.

    A degenerate rotation (zero or non-finite quaternion) gives `default_yaw`.
    """
    t = transform.translation
    return t.x, t.y, yaw_from_quaternion(transform.rotation, default=default_yaw)
