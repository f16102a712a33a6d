"""The navigation stand-ins against the kinematic fake simulator: move_base outcomes, amcl, map_server."""
import math

from tests.harness.plugin import wait_for


def test_reachable_goal_succeeds_and_the_robot_is_there(ros_client, nav_stack, nav_tools):
    import actionlib
    from nav_msgs.msg import Path

    gt, started = nav_stack("amcl")
    plans = []
    sub = ros_client.Subscriber("/move_base/GlobalPlanner/plan", Path, plans.append)
    client = nav_tools.client(ros_client, started)
    client.send_goal(nav_tools.goal(7.0, 2.2, math.pi / 2))
    assert client.wait_for_result(ros_client.Duration(90)), f"no result:\n{started['move_base'].log_tail()}"
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED, client.get_goal_status_text()
    x, y, yaw = gt.pose
    assert math.hypot(x - 7.0, y - 2.2) <= 0.15 + 0.05  # xy_goal_tolerance (+ one control step)
    assert abs(math.remainder(yaw - math.pi / 2, 2 * math.pi)) <= 0.15 + 0.05
    wait_for(lambda: plans, 5, what="a plan on move_base/GlobalPlanner/plan")
    assert plans[0].header.frame_id == "map" and len(plans[0].poses) > 10
    assert max(p.pose.position.y for p in plans[0].poses) > 3.7  # round the rack's short end
    sub.unregister()


def test_goal_inside_a_rack_is_aborted_and_cancel_preempts_and_stops(ros_client, nav_stack, nav_tools):
    import actionlib

    gt, started = nav_stack("amcl")
    client = nav_tools.client(ros_client, started)
    client.send_goal(nav_tools.goal(4.0, 2.2, 0.0))
    assert client.wait_for_result(ros_client.Duration(30))
    assert client.get_state() == actionlib.GoalStatus.ABORTED
    assert "inside an obstacle" in client.get_goal_status_text()

    client.send_goal(nav_tools.goal(7.0, 2.2, 0.0))
    wait_for(lambda: gt.speed and gt.speed[0] > 0.1, 30, what="the robot driving")
    client.cancel_goal()
    assert client.wait_for_result(ros_client.Duration(10))
    assert client.get_state() == actionlib.GoalStatus.PREEMPTED
    wait_for(lambda: gt.speed == (0.0, 0.0), 5, what="the robot stopping after cancel")
    stopped_at, stamp = gt.pose, gt.stamp_s
    wait_for(lambda: gt.stamp_s > stamp + 2.0, 10, what="two seconds of sim time")
    assert math.hypot(gt.pose[0] - stopped_at[0], gt.pose[1] - stopped_at[1]) < 0.01


def test_new_goal_preempts_the_current_one(ros_client, nav_stack, nav_tools):
    import actionlib

    gt, started = nav_stack("amcl")
    first = nav_tools.client(ros_client, started)
    first.send_goal(nav_tools.goal(7.0, 2.2, 0.0))
    wait_for(lambda: gt.speed and gt.speed[0] > 0.05, 30, what="the robot driving")
    second = nav_tools.client(ros_client, started)
    second.send_goal(nav_tools.goal(1.0, 4.3, 0.0))
    assert first.wait_for_result(ros_client.Duration(10))
    assert first.get_state() == actionlib.GoalStatus.PREEMPTED
    assert second.wait_for_result(ros_client.Duration(60))
    assert second.get_state() == actionlib.GoalStatus.SUCCEEDED, second.get_goal_status_text()
    assert math.hypot(gt.pose[0] - 1.0, gt.pose[1] - 4.3) <= 0.2


def test_wrong_initial_pose_converges_to_the_truth(ros_client, nav_stack):
    from geometry_msgs.msg import PoseWithCovarianceStamped

    gt, started = nav_stack("amcl", amcl_args=["_convergence_time:=2.0", "_initial_pose_hold:=1.0"])
    poses = []
    sub = ros_client.Subscriber("/amcl_pose", PoseWithCovarianceStamped, poses.append)
    wait_for(lambda: poses, 20, what=f"/amcl_pose\n{started['amcl'].log_tail()}")
    assert math.hypot(poses[-1].pose.pose.position.x - gt.pose[0], poses[-1].pose.pose.position.y - gt.pose[1]) < 0.01
    pub = ros_client.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=1, latch=True)
    wrong = PoseWithCovarianceStamped()
    wrong.header.frame_id = "map"
    wrong.pose.pose.position.x, wrong.pose.pose.position.y = gt.pose[0] + 1.0, gt.pose[1] - 0.5
    wrong.pose.pose.orientation.w = 1.0
    t0 = gt.stamp_s
    pub.publish(wrong)

    def error():
        p = poses[-1].pose.pose.position
        return math.hypot(p.x - gt.pose[0], p.y - gt.pose[1])

    wait_for(lambda: error() > 0.9, 10, what="the wrong initial pose being believed")
    wait_for(lambda: error() < 0.05, 20, what="convergence to the truth")
    assert gt.stamp_s - t0 > 1.0  # believed at least for initial_pose_hold of sim time
    pub.unregister()
    sub.unregister()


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
