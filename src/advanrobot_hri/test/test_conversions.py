import math

import genpy
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import OccupancyGrid, Path
from sensor_msgs.msg import BatteryState, Image

from advanrobot_hri import conversions
from advanrobot_hri.mock import message_class


def roundtrip(msg):
    return conversions.dict_to_message(type(msg), conversions.message_to_dict(msg), message_class)


def test_time_nested_and_arrays_roundtrip():
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = genpy.Time(12, 345)
    msg.header.frame_id = "map"
    msg.pose.pose.position.x = 1.5
    msg.pose.covariance = [float(i) for i in range(36)]
    d = conversions.message_to_dict(msg)
    assert d["header"]["stamp"] == {"secs": 12, "nsecs": 345}
    assert d["pose"]["pose"]["position"]["x"] == 1.5 and len(d["pose"]["covariance"]) == 36
    assert roundtrip(msg) == msg


def test_uint8_array_is_base64_and_int8_a_list():
    image = Image(height=1, width=3, encoding="mono8", step=3, data=bytes([0, 127, 255]))
    d = conversions.message_to_dict(image)
    assert d["data"] == "AH//"
    assert roundtrip(image).data == bytes([0, 127, 255])
    from_list = conversions.dict_to_message(Image, {"data": [1, 2]}, message_class)
    assert from_list.data == b"\x01\x02"
    grid = OccupancyGrid()
    grid.data = [-1, 0, 100]
    assert conversions.message_to_dict(grid)["data"] == [-1, 0, 100]


def test_non_finite_floats_become_null():
    battery = BatteryState(voltage=math.nan, percentage=0.5, cell_voltage=[math.inf, 3.7])
    d = conversions.message_to_dict(battery)
    assert d["voltage"] is None and d["percentage"] == 0.5 and d["cell_voltage"] == [None, 3.7]


def test_array_of_messages():
    path = Path()
    pose_class = message_class("geometry_msgs/PoseStamped")
    path.poses = [conversions.dict_to_message(pose_class, {"pose": {"position": {"x": float(i)}}}, message_class)
                  for i in range(3)]
    d = conversions.message_to_dict(path)
    assert [p["pose"]["position"]["x"] for p in d["poses"]] == [0.0, 1.0, 2.0]
    assert roundtrip(path) == path


@pytest.mark.parametrize("data, where", [
    ({"linear": {"x": "fast"}}, "msg.linear.x"),
    ({"linear": {"w": 1.0}}, "has no field"),
    ({"angular": 3}, "msg.angular: expected an object"),
    ({"linear": {"x": True}}, "msg.linear.x"),
    ({"linear": {"x": 10 ** 400}}, "too large for float64"),
])
def test_bad_input_names_the_field(data, where):
    with pytest.raises(conversions.ConversionError, match=where):
        conversions.dict_to_message(Twist, data, message_class)


def test_integer_ranges_and_fixed_arrays():
    with pytest.raises(conversions.ConversionError, match="out of range for uint32"):
        conversions.dict_to_message(Image, {"height": -1}, message_class)
    with pytest.raises(conversions.ConversionError, match="exactly 36"):
        conversions.dict_to_message(PoseWithCovarianceStamped, {"pose": {"covariance": [0.0]}}, message_class)
    with pytest.raises(conversions.ConversionError, match="base64"):
        conversions.dict_to_message(Image, {"data": "!!"}, message_class)
    with pytest.raises(conversions.ConversionError, match="secs"):
        conversions.dict_to_message(message_class("std_msgs/Header"), {"stamp": {"secs": "1"}}, message_class)


def test_defaults_for_missing_fields():
    twist = conversions.dict_to_message(Twist, {"linear": {"x": 0.2}}, message_class)
    assert twist.linear.x == 0.2 and twist.angular.z == 0.0
