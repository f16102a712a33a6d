"""The stand-ins against the kinematic fake simulator (goal pre-emption) and map_server on its own.

Goal outcomes, amcl and mapping through the real simulator are in test_sim_launch_nav.py.
"""
import math

from tests.harness.plugin import wait_for


def test_new_goal_preempts_the_current_one(ros_client, nav_stack, nav_tools):
    import actionlib

    gt, started = nav_stack("amcl")
    first = nav_tools.client(ros_client, started)
    first.send_goal(nav_tools.goal(7.0, 2.2, 0.0))
    wait_for(lambda: gt.speed and gt.speed[0] > 0.05, 30, what="the robot driving")
    second = nav_tools.client(ros_client, started)
    # in the odom frame (transformed with tf2): the fake's odom starts at the start pose (1.0, 2.2, 0) of map
    second.send_goal(nav_tools.goal(0.0, 2.1, 0.0, frame="odom"))
    assert first.wait_for_result(ros_client.Duration(10))
    assert first.get_state() == actionlib.GoalStatus.PREEMPTED
    assert second.wait_for_result(ros_client.Duration(60))
    assert second.get_state() == actionlib.GoalStatus.SUCCEEDED, second.get_goal_status_text()
    x, y, _ = gt.settled()
    assert math.hypot(x - 1.0, y - 4.3) <= 0.2


def test_map_server_static_map_change_map_and_errors(ros_client, spawn, rack_room_map, tmp_path):
    from nav_msgs.msg import OccupancyGrid
    from nav_msgs.srv import GetMap, LoadMap, LoadMapResponse

    from advanrobot_sim.map_io import OccupancyMap, save_map

    server = spawn(["rosrun", "advanrobot_sim", "map_server", rack_room_map], name="map_server")
    ros_client.wait_for_service("/static_map", 30)
    first = ros_client.ServiceProxy("/static_map", GetMap)().map
    assert (first.info.width, first.info.height) == (180, 120)
    maps = []
    sub = ros_client.Subscriber("/map", OccupancyGrid, maps.append)
    wait_for(lambda: maps, 10, what="latched /map")
    import numpy as np

    other = save_map(OccupancyMap(np.zeros((30, 40), dtype=np.int8), 0.1, (1.0, 2.0, 0.0)), str(tmp_path / "other"))
    change = ros_client.ServiceProxy("/change_map", LoadMap)
    res = change(other)
    assert res.result == LoadMapResponse.RESULT_SUCCESS
    assert (res.map.info.width, res.map.info.height) == (40, 30)
    wait_for(lambda: maps[-1].info.width == 40, 10, what="/map republished after change_map")
    assert change(str(tmp_path / "missing.yaml")).result == LoadMapResponse.RESULT_MAP_DOES_NOT_EXIST
    (tmp_path / "bad.yaml").write_text("image: other.pgm\n")
    assert change(str(tmp_path / "bad.yaml")).result == LoadMapResponse.RESULT_INVALID_MAP_METADATA
    assert ros_client.ServiceProxy("/static_map", GetMap)().map.info.width == 40  # the good map stays
    sub.unregister()
    server.stop()

    bad = spawn(["rosrun", "advanrobot_sim", "map_server", str(tmp_path / "missing.yaml")], name="map_server_bad")
    wait_for(lambda: not bad.running(), 20, what="map_server to exit on a missing file")
    assert bad.returncode() != 0
    assert "missing.yaml" in bad.log_tail()


def test_a_bad_parameter_stops_the_node_with_its_name(ros_client, spawn):
    node = spawn(["rosrun", "advanrobot_sim", "move_base", "__name:=move_base_bad", "_max_vel_x:=-0.3"],
                 name="move_base_bad")
    wait_for(lambda: not node.running(), 30, what="move_base stand-in to refuse the parameter")
    assert node.returncode() != 0
    assert "max_vel_x" in node.log_tail()


def test_amcl_resends_its_last_map_to_odom_while_odom_is_missing(ros_client, spawn):
    """Like amcl, which re-sends its last map→odom at every scan it does not update on: a stand-in that stopped
    sending while odom→base lagged let map→odom age out of the listeners' 10 s buffers (the task manager then
    stored reads without a pose; a clean-clone CI run of mission.test failed on it)."""
    import tf2_ros
    from geometry_msgs.msg import TransformStamped
    from nav_msgs.msg import Odometry
    from tf2_msgs.msg import TFMessage

    amcl = spawn(["rosrun", "advanrobot_sim", "amcl", "_tf_publish_rate:=50.0"], name="amcl")
    stamps = []

    def on_tf(msg):
        stamps.extend(t.header.stamp.to_sec() for t in msg.transforms if t.child_frame_id == "odom")

    sub = ros_client.Subscriber("/tf", TFMessage, on_tf, queue_size=50)
    broadcaster = tf2_ros.TransformBroadcaster()
    odom = TransformStamped()
    odom.header.frame_id, odom.child_frame_id = "odom", "base_footprint"
    odom.transform.rotation.w = 1.0
    truth = Odometry()
    truth.header.frame_id, truth.child_frame_id = "map", "base_footprint"
    truth.pose.pose.position.x, truth.pose.pose.orientation.w = 1.5, 1.0
    pub = ros_client.Publisher("/sim/ground_truth", Odometry, queue_size=5)

    def send_truth(stamp):
        truth.header.stamp = stamp
        pub.publish(truth)

    # odom→base and ground truth at the same stamps until the stand-in's first map→odom
    def send_both():
        stamp = ros_client.Time.now()
        odom.header.stamp = stamp
        broadcaster.sendTransform(odom)
        send_truth(stamp)
        return stamps and stamp

    first = wait_for(send_both, 30, what=lambda: f"a first map→odom from the amcl stand-in\n{amcl.log_tail()}")
    # then 15 s of ground truth without any odom→base at those stamps
    for k in range(1, 151):
        send_truth(first + ros_client.Duration(0.1 * k))
    wait_for(lambda: max(stamps) >= first.to_sec() + 14.0, 30,
             what=lambda: f"map→odom re-sent with the ground truth's stamps (the last "
                          f"{max(stamps) - first.to_sec():.1f} s after the first)\n{amcl.log_tail()}")
    sub.unregister()
