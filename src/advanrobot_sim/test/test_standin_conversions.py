"""Message conversions of the navigation stand-ins (no master needed: messages are plain classes)."""
import math

import genpy
import numpy as np
import pytest
from geometry_msgs.msg import Quaternion

from advanrobot_sim import nav_conversions as conv
from advanrobot_sim.map_io import OccupancyMap


def test_occupancy_grid_round_trip_keeps_rows_and_origin():
    grid = np.zeros((3, 4), dtype=np.int8)
    grid[0, 3] = 100  # lowest row, last column
    grid[2, 0] = -1
    msg = conv.occupancy_grid_msg(OccupancyMap(grid, 0.05, (1.0, -2.0, 0.0)), "map", genpy.Time(5))
    assert (msg.info.width, msg.info.height) == (4, 3)
    assert msg.data[3] == 100 and msg.data[8] == -1  # row-major from the lowest row, as OccupancyGrid
    back = conv.occupancy_map_from_msg(msg)
    assert np.array_equal(back.grid, grid)
    assert back.origin == pytest.approx((1.0, -2.0, 0.0))


def test_move_base_quaternion_check():
    assert conv.quaternion_is_valid(conv.yaw_to_quaternion(2.0))
    assert not conv.quaternion_is_valid(Quaternion(0, 0, 0, 0))          # all zeros: refused like move_base
    assert not conv.quaternion_is_valid(Quaternion(0.7071, 0, 0, 0.7071))  # tilted out of the plane


def test_path_headings_follow_the_path_and_end_at_the_goal_heading():
    msg = conv.path_msg([(0, 0), (1, 0), (1, 1)], goal_yaw=math.pi, frame="map", stamp=genpy.Time(5))
    yaws = [conv.quaternion_to_yaw(p.pose.orientation) for p in msg.poses]
    assert yaws == pytest.approx([0.0, math.pi / 2, math.pi])
