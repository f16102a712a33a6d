"""The stand-ins against the kinematic fake simulator (goal pre-emption) and map_server on its own.

Goal outcomes, amcl and mapping through the real simulator are in test_sim_launch_nav.py.
"""
import math

import pytest

from tests.harness.plugin import wait_for


def test_new_goal_preempts_the_current_one(ros_client, nav_stack, nav_tools):
    import actionlib

    gt, started = nav_stack("amcl", amcl_args=("_noise_scale:=0.0",))  # checks pre-emption, not localisation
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
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid
    from nav_msgs.srv import GetMap, LoadMap, LoadMapResponse

    from advanrobot_sim.map_io import OccupancyMap, save_map, write_frame_record

    server = spawn(["rosrun", "advanrobot_sim", "map_server", rack_room_map], name="map_server")
    ros_client.wait_for_service("/static_map", 30)
    first = ros_client.ServiceProxy("/static_map", GetMap)().map
    assert (first.info.width, first.info.height) == (180, 120)
    maps, frames = [], []
    sub = ros_client.Subscriber("/map", OccupancyGrid, maps.append)
    frame_sub = ros_client.Subscriber("/sim/served_map_frame", PoseStamped, frames.append)
    wait_for(lambda: maps and frames, 10, what="latched /map and /sim/served_map_frame")
    # simulation only: each served map's recorded frame in the world, stamped as its /map; none for a world plan
    assert frames[-1].header.stamp == maps[-1].header.stamp and frames[-1].header.frame_id == ""
    import numpy as np

    other = save_map(OccupancyMap(np.zeros((30, 40), dtype=np.int8), 0.1, (1.0, 2.0, 0.0)), str(tmp_path / "other"))
    write_frame_record(str(tmp_path / "other"), (0.6, 1.1, 0.4))   # as the map_saver stand-in writes it
    change = ros_client.ServiceProxy("/change_map", LoadMap)
    res = change(other)
    assert res.result == LoadMapResponse.RESULT_SUCCESS
    assert res.map.info.width == 0  # map_server noetic leaves the response's map empty
    wait_for(lambda: maps[-1].info.width == 40, 10, what="/map republished after change_map")
    wait_for(lambda: frames[-1].header.stamp == maps[-1].header.stamp, 10, what="the new map's frame record")
    assert frames[-1].header.frame_id == "world"
    p = frames[-1].pose
    assert (p.position.x, p.position.y, 2 * math.atan2(p.orientation.z, p.orientation.w)) == \
        pytest.approx((0.6, 1.1, 0.4))
    frame_sub.unregister()
    # every failure is RESULT_UNDEFINED_FAILURE in map_server noetic (main.cpp, changeMapCallback)
    assert change(str(tmp_path / "missing.yaml")).result == LoadMapResponse.RESULT_UNDEFINED_FAILURE
    (tmp_path / "bad.yaml").write_text("image: other.pgm\n")
    assert change(str(tmp_path / "bad.yaml")).result == LoadMapResponse.RESULT_UNDEFINED_FAILURE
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


def _scan(stamp, n=181):
    from sensor_msgs.msg import LaserScan

    scan = LaserScan()
    scan.header.stamp, scan.header.frame_id = stamp, "base_footprint"
    scan.angle_min, scan.angle_increment = -math.pi / 2, math.pi / (n - 1)
    scan.range_min, scan.range_max = 0.05, 10.0
    scan.ranges = [3.0] * n
    return scan


class _FakeRobot:
    """Publishes /sim/ground_truth, odom→base_footprint on tf and /scan at given stamps (robot standing still)."""

    def __init__(self, ros_client, x=1.5, y=2.2):
        import tf2_ros
        from geometry_msgs.msg import TransformStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import LaserScan

        self.broadcaster = tf2_ros.TransformBroadcaster()
        self.odom = TransformStamped()
        self.odom.header.frame_id, self.odom.child_frame_id = "odom", "base_footprint"
        self.odom.transform.rotation.w = 1.0
        self.truth = Odometry()
        self.truth.header.frame_id, self.truth.child_frame_id = "map", "base_footprint"
        self.truth.pose.pose.position.x, self.truth.pose.pose.position.y = x, y
        self.truth.pose.pose.orientation.w = 1.0
        self.truth_pub = ros_client.Publisher("/sim/ground_truth", Odometry, queue_size=5)
        self.scan_pub = ros_client.Publisher("/scan", LaserScan, queue_size=5)

    def send(self, stamp, odom=True):
        if odom:
            self.odom.header.stamp = stamp
            self.broadcaster.sendTransform(self.odom)
        self.truth.header.stamp = stamp
        self.truth_pub.publish(self.truth)
        self.scan_pub.publish(_scan(stamp))


def test_amcl_resends_its_last_map_to_odom_while_odom_is_missing(ros_client, spawn, rack_room_map):
    """Like amcl, which re-sends its last map→odom at every scan it does not update on: a stand-in that stopped
    sending while odom→base lagged let map→odom age out of the listeners' 10 s buffers (the task manager then
    stored reads without a pose; a clean-clone CI run of mission.test failed on it)."""
    from tf2_msgs.msg import TFMessage

    spawn(["rosrun", "advanrobot_sim", "map_server", rack_room_map], name="map_server")
    amcl = spawn(["rosrun", "advanrobot_sim", "amcl"], name="amcl")
    stamps = []

    def on_tf(msg):
        stamps.extend(t.header.stamp.to_sec() for t in msg.transforms if t.child_frame_id == "odom")

    sub = ros_client.Subscriber("/tf", TFMessage, on_tf, queue_size=50)
    robot = _FakeRobot(ros_client)

    # odom→base, ground truth and scans at the same stamps until the stand-in's first map→odom
    def send_all():
        stamp = ros_client.Time.now()
        robot.send(stamp)
        return stamps and stamp

    first = wait_for(send_all, 30, what=lambda: f"a first map→odom from the amcl stand-in\n{amcl.log_tail()}")
    # then 15 s of scans and ground truth without any odom→base at those stamps
    for k in range(1, 151):
        robot.send(first + ros_client.Duration(0.1 * k), odom=False)
    wait_for(lambda: max(stamps) >= first.to_sec() + 14.0, 30,
             what=lambda: f"map→odom re-sent with the scans' stamps (the last {max(stamps) - first.to_sec():.1f} "
                          f"s after the first)\n{amcl.log_tail()}")
    sub.unregister()


@pytest.mark.parametrize("use_map_topic", [False, True])
def test_amcl_reads_the_map_as_amcl_does_and_publishes_after_updates(ros_client, spawn, rack_room_map, tmp_path,
                                                                      use_map_topic):
    """use_map_topic false (amcl's default): the map once from static_map, so change_map never reaches it; true:
    every /map re-initialises the filter, which publishes at the next scan. /amcl_pose comes only after a filter
    update: the first scan, request_nomotion_update, a new map, or update_min_d of odometry."""
    import numpy as np
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.srv import LoadMap
    from std_srvs.srv import Empty
    from tf2_msgs.msg import TFMessage

    from advanrobot_sim.map_io import OccupancyMap, save_map

    other = save_map(OccupancyMap(np.zeros((60, 100), dtype=np.int8), 0.05, (0.0, 0.0, 0.0)), str(tmp_path / "o"))
    spawn(["rosrun", "advanrobot_sim", "map_server", rack_room_map], name="map_server")
    robot = _FakeRobot(ros_client)
    tf_stamps, poses = [], []
    tf_sub = ros_client.Subscriber("/tf", TFMessage, lambda m: tf_stamps.extend(
        t.header.stamp.to_sec() for t in m.transforms if t.child_frame_id == "odom"), queue_size=100)
    clock = {"t": ros_client.Time.now()}

    def scan():
        clock["t"] += ros_client.Duration(0.05)
        robot.send(clock["t"])

    def tick(n=1):
        """n scans at 0.05 s steps; returns once amcl has sent map→odom for the last (it does at every scan)."""
        for _ in range(n):
            scan()
        last = clock["t"].to_sec() + 0.1  # + amcl's transform_tolerance
        wait_for(lambda: tf_stamps and max(tf_stamps) >= last - 1e-6, 10, what="map→odom for the last scan")

    node = spawn(["rosrun", "advanrobot_sim", "amcl", f"_use_map_topic:={str(use_map_topic).lower()}",
                  "_noise_scale:=0.0", "_resample_interval:=1"], name="amcl")
    sub = ros_client.Subscriber("/amcl_pose", PoseWithCovarianceStamped, poses.append)
    wait_for(lambda: scan() or poses, 30, what=lambda: f"a first /amcl_pose\n{node.log_tail()}")
    tick(20)
    assert len(poses) == 1, "standing still, amcl publishes no new pose"
    ros_client.ServiceProxy("/request_nomotion_update", Empty)()
    tick(2)
    wait_for(lambda: len(poses) == 2, 10, what="/amcl_pose after request_nomotion_update")
    assert ros_client.ServiceProxy("/change_map", LoadMap)(other).result == 0
    if use_map_topic:
        wait_for(lambda: tick() or len(poses) == 3, 10, what="/amcl_pose after the new /map")
    else:
        tick(20)
        assert len(poses) == 2, "use_map_topic false: the map changed on map_server never reaches amcl"
    sub.unregister()
    tf_sub.unregister()


def test_amcl_takes_the_map_and_the_initial_pose_in_the_order_they_were_sent(ros_client, spawn):
    """amcl handles /map and /initialpose in the order they come, which is the order they were sent: an initial pose
    given before the first map or sent after a map stays; a map sent after it re-initialises at the saved pose. The
    stand-in's threads handled a big /map after the mission's /initialpose that followed it, and re-initialised at a
    pose saved mid-turn (issue 21: test_demo_store's zone crossing then found no plan)."""
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid

    from advanrobot_sim import nav_conversions as conv

    saved = (0.5, 0.5, 0.0)
    spawn(["rosrun", "advanrobot_sim", "amcl", "_use_map_topic:=true", "_noise_scale:=0.0", "_resample_interval:=1",
           "_save_pose_rate:=0.0", *(f"_initial_pose_{k}:={v}" for k, v in zip("xya", saved))], name="amcl")
    robot = _FakeRobot(ros_client)
    poses = []
    sub = ros_client.Subscriber("/amcl_pose", PoseWithCovarianceStamped, lambda m: poses.append(
        conv.pose_to_tuple(m.pose.pose)))
    # the harness's client and master serve the whole session: a latched /map left behind would be every later
    # test's map, so both publishers go at the end, pass or fail
    map_pub = ros_client.Publisher("/map", OccupancyGrid, queue_size=5, latch=True)
    pose_pub = ros_client.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=5)
    try:
        _check_map_and_initial_pose_order(ros_client, robot, poses, map_pub, pose_pub, saved)
    finally:
        for topic in (map_pub, pose_pub, sub):
            topic.unregister()


def _check_map_and_initial_pose_order(ros_client, robot, poses, map_pub, pose_pub, saved):
    import numpy as np
    from geometry_msgs.msg import PoseWithCovarianceStamped

    from advanrobot_sim import nav_conversions as conv
    from advanrobot_sim.map_io import OccupancyMap

    wait_for(lambda: pose_pub.get_num_connections() > 0 and map_pub.get_num_connections() > 0, 30,
             what="the amcl stand-in subscribed to /initialpose and /map")
    grid = OccupancyMap(np.zeros((60, 100), dtype=np.int8), 0.05, (0.0, 0.0, 0.0))
    clock = {"t": ros_client.Time.now()}

    def later(dt=0.05):
        clock["t"] += ros_client.Duration(dt)
        return clock["t"]

    def send_map(stamp):
        map_pub.publish(conv.occupancy_grid_msg(grid, "map", stamp))

    def send_initial(pose, stamp):
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id, msg.header.stamp = "map", stamp
        msg.pose.pose = conv.tuple_to_pose(pose)
        pose_pub.publish(msg)

    def next_pose(what):
        n = len(poses)
        wait_for(lambda: robot.send(later()) or len(poses) > n, 15, what=what)
        return poses[-1]

    first_initial = (1.6, 2.1, 0.3)
    send_initial(first_initial, later())
    robot.send(later())   # no map yet: amcl publishes nothing, keeps the pose
    send_map(later())
    assert next_pose("the first /amcl_pose") == pytest.approx(first_initial, abs=1e-6), "given before the first map"
    send_map(later())
    assert next_pose("/amcl_pose after a new map") == pytest.approx(saved, abs=1e-6), "a map sent after the pose"
    sent_before = later()
    second_initial = (1.4, 2.3, -0.2)
    send_initial(second_initial, later())
    assert next_pose("/amcl_pose after /initialpose") == pytest.approx(second_initial, abs=1e-6)
    send_map(sent_before)   # a map sent before that pose, handled after it
    assert next_pose("/amcl_pose after the late map") == pytest.approx(second_initial, abs=1e-6), \
        "a map sent before the initial pose must not undo it"
