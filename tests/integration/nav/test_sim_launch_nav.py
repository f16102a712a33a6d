"""The navigation stand-ins through the simulator's sim.launch on demo_store (nav:=amcl and nav:=mapping).

demo_store: racks S01..S04 span x 1.2..7.5 m at y 0.3, 1.9, 3.5, 5.1; the aisles run along y = 1.1,
2.7 and 4.3; the movable obstacle `blocker_zone_2` (0.5 m box at (4.35, 2.7)) blocks the middle aisle.
"""
import math

import numpy as np
import pytest

from tests.harness.plugin import wait_for

SIM_ARGS = ["world:=demo_store", "rtf:=10", "laser_rate:=10", "camera_rate:=0", "readers:=reader_1"]


@pytest.fixture
def sim_nav(ros_client, spawn):
    """Start sim.launch with a nav mode; returns (GroundTruth, launch process)."""
    import contextlib

    from tests.integration.nav.conftest import GroundTruth

    made = []

    def _start(nav, *extra, amcl_noise_scale=1.0):
        launch = spawn(["roslaunch", "advanrobot_sim", "sim.launch", f"nav:={nav}", *SIM_ARGS,
                        f"amcl_noise_scale:={amcl_noise_scale}", *extra], name=f"sim_{nav}")
        gt = GroundTruth(ros_client)
        made.append(gt)
        wait_for(lambda: gt.pose is not None or not launch.running(), 60, what="/sim/ground_truth")
        assert launch.running(), f"sim.launch exited:\n{launch.log_tail(60)}"
        return gt, launch

    yield _start
    for gt in made:
        gt.close()
    with contextlib.suppress(KeyError):
        ros_client.delete_param("/use_sim_time")


def _client(ros_client, launch):
    import actionlib
    from move_base_msgs.msg import MoveBaseAction

    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    assert client.wait_for_server(ros_client.Duration(60)), f"no move_base:\n{launch.log_tail(60)}"
    return client


def _goal(x, y, yaw):
    from move_base_msgs.msg import MoveBaseGoal

    g = MoveBaseGoal()
    g.target_pose.header.frame_id = "map"
    g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
    g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return g


def _inject(ros_client, fault, target="", enable=True, values=()):
    from advanrobot_msgs.srv import InjectFault

    ros_client.wait_for_service("/sim/inject_fault", 20)
    res = ros_client.ServiceProxy("/sim/inject_fault", InjectFault)(fault=fault, target=target, enable=enable,
                                                                     values=list(values))
    assert res.success, res.message


def test_demo_store_shelf_goal_reachable_goal_blocked_aisle_and_cancel(ros_client, sim_nav):
    import actionlib
    from nav_msgs.msg import Path

    # goal outcomes checked by ground truth within the goal tolerance: a perfect localisation (the stand-in's error,
    # like real amcl's ~0.1 m, would move where the robot stops; that is measured by the mission tests)
    gt, launch = sim_nav("amcl", amcl_noise_scale=0.0)
    client = _client(ros_client, launch)
    plans, track = [], []
    sub = ros_client.Subscriber("/move_base/GlobalPlanner/plan", Path, plans.append)
    client.send_goal(_goal(4.35, 1.9, 0.0))  # inside shelf S02
    assert client.wait_for_result(ros_client.Duration(60))  # after planner_patience and the two resets
    assert client.get_state() == actionlib.GoalStatus.ABORTED, client.get_goal_status_text()
    assert client.get_goal_status_text().startswith("Failed to find a valid plan. Even after executing recovery")

    client.send_goal(_goal(8.1, 2.7, math.pi))  # the end of zone 1
    assert client.wait_for_result(ros_client.Duration(120)), f"no result:\n{launch.log_tail(40)}"
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED, client.get_goal_status_text()
    x, y, yaw = gt.settled()
    assert math.hypot(x - 8.1, y - 2.7) <= 0.2
    assert abs(math.remainder(yaw - math.pi, 2 * math.pi)) <= 0.2
    wait_for(lambda: plans, 5, what="a plan on move_base/GlobalPlanner/plan")
    assert plans[0].header.frame_id == "map" and len(plans[0].poses) > 20
    first_plans = len(plans)

    # block the middle aisle, then ask for the far end of it: a re-plan round the racks, or ABORTED
    _inject(ros_client, "block_aisle", "blocker_zone_2", True)
    client.send_goal(_goal(0.6, 2.7, math.pi))
    while not client.wait_for_result(ros_client.Duration(0.2)):
        track.append(gt.pose)
        assert len(track) < 900, "no result within 180 s"
    state = client.get_state()
    assert state in (actionlib.GoalStatus.SUCCEEDED, actionlib.GoalStatus.ABORTED), client.get_goal_status_text()
    track = np.array(track)
    box_clearance = np.max(np.abs(track[:, :2] - (4.35, 2.7)), axis=1).min()
    assert box_clearance > 0.25 + 0.2, f"the robot came within {box_clearance:.2f} m of the blocker's centre"
    if state == actionlib.GoalStatus.SUCCEEDED:
        x, y, _ = gt.settled()
        assert math.hypot(x - 0.6, y - 2.7) <= 0.2
        along_racks = track[(track[:, 0] > 2.0) & (track[:, 0] < 6.5)]
        assert len(along_racks) and np.abs(along_racks[:, 1] - 2.7).min() > 1.0  # drove down another aisle
        assert len(plans) >= first_plans + 2
    sub.unregister()
    _inject(ros_client, "block_aisle", "blocker_zone_2", False)

    client.send_goal(_goal(8.1, 4.3, 0.0))  # cancel while driving: PREEMPTED, and the base stops
    wait_for(lambda: gt.speed[0] > 0.1, 30, what="the robot driving")
    client.cancel_goal()
    assert client.wait_for_result(ros_client.Duration(10))
    assert client.get_state() == actionlib.GoalStatus.PREEMPTED
    wait_for(lambda: abs(gt.speed[0]) < 1e-3 and abs(gt.speed[1]) < 1e-3, 10, what="the base stopping")


def test_demo_store_initial_pose_jump_and_change_map(ros_client, sim_nav):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid
    from nav_msgs.srv import LoadMap, LoadMapResponse
    from std_srvs.srv import Empty

    gt, launch = sim_nav("amcl", amcl_noise_scale=0.0)  # re-localisation and the fault, without the error model
    poses, maps = [], []
    subs = [ros_client.Subscriber("/amcl_pose", PoseWithCovarianceStamped, poses.append),
            ros_client.Subscriber("/map", OccupancyGrid, maps.append)]
    wait_for(lambda: poses and maps, 30, what=f"/amcl_pose and /map\n{launch.log_tail(40)}")

    def error():
        p = poses[-1].pose.pose.position
        return math.hypot(p.x - gt.pose[0], p.y - gt.pose[1])

    wait_for(lambda: error() < 0.05, 10, what="the estimate at the truth")
    wrong = PoseWithCovarianceStamped()
    wrong.header.frame_id = "map"
    wrong.pose.pose.position.x, wrong.pose.pose.position.y = gt.pose[0] + 0.8, gt.pose[1] + 0.4
    wrong.pose.pose.orientation.w = 1.0
    pub = ros_client.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=1, latch=True)
    pub.publish(wrong)
    wait_for(lambda: error() > 0.8, 10, what="the wrong initial pose being believed")
    # amcl converges as its filter updates: on motion, or on request_nomotion_update (the robot stands here)
    nomotion = ros_client.ServiceProxy("/request_nomotion_update", Empty)

    def converged():
        nomotion()
        return error() < 0.05

    wait_for(converged, 30, what="convergence to the truth after /initialpose")

    _inject(ros_client, "localization_jump", values=(0.5, 0.0, 0.0))  # the simulator's fault
    wait_for(lambda: abs(error() - 0.5) < 0.05, 10, what="the localization jump in /amcl_pose")

    width = maps[-1].info.width
    import rospkg

    other = rospkg.RosPack().get_path("advanrobot_sim") + "/maps/library_aisle/map.yaml"
    res = ros_client.ServiceProxy("/change_map", LoadMap)(other)
    assert res.result == LoadMapResponse.RESULT_SUCCESS
    wait_for(lambda: maps[-1].info.width != width, 10, what="/map switched by change_map")
    from advanrobot_sim.map_io import load_map

    assert maps[-1].info.width == load_map(other).width
    for s in subs:
        s.unregister()
    pub.unregister()


def test_demo_store_mapping_run_and_map_saver(ros_client, sim_nav, spawn, tmp_path):
    """gmapping's frames and map: the map frame is the odom frame at the first scan (the robot's start pose here,
    away from the world origin and turned), map→odom the identity at first; /map's metadata as slam_gmapping's
    (origin xmin, ymin; whole 32-cell patches; no map_load_time); map_saver's YAML with `image:` as given."""
    import actionlib
    import tf2_ros
    from nav_msgs.msg import MapMetaData

    from advanrobot_sim.map_io import load_map, map_from_world, read_frame_record
    from advanrobot_sim.se2 import compose, inverse
    from advanrobot_sim.world import load_world

    start = (0.6, 1.1, 0.4)   # the odometry's origin: the base starts there
    meta = []
    meta_sub = ros_client.Subscriber("/map_metadata", MapMetaData, meta.append, queue_size=5)
    gt, launch = sim_nav("mapping", f"start_pose:=[{start[0]}, {start[1]}, {start[2]}]")
    buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(buffer)

    def map_pose():
        t = buffer.lookup_transform("map", "base_footprint", ros_client.Time(0), ros_client.Duration(0.5))
        q = t.transform.rotation
        return t.transform.translation.x, t.transform.translation.y, 2 * math.atan2(q.z, q.w)

    wait_for(lambda: meta, 60, what="the first /map_metadata")
    first = meta[0]
    assert (first.origin.position.x, first.origin.position.y) == pytest.approx((-10.0, -10.0))  # xmin, ymin
    assert (first.width, first.height) == (384, 384)   # 20 m / 0.05 = 400 cells, 12 whole patches of 32
    assert first.origin.orientation.w == 1.0 and first.map_load_time.is_zero()
    assert map_pose() == pytest.approx((0.0, 0.0, 0.0), abs=0.02)   # the robot stands at the map's origin
    client = _client(ros_client, launch)
    to_map = inverse(start)
    for world_goal in ((8.1, 2.7, math.pi), (0.6, 4.3, 0.0)):  # zone 1 and zone 2 of the demo, in the map frame
        client.send_goal(_goal(*compose(to_map, world_goal)))
        assert client.wait_for_result(ros_client.Duration(150)), f"no result:\n{launch.log_tail(40)}"
        assert client.get_state() == actionlib.GoalStatus.SUCCEEDED, client.get_goal_status_text()
    truth = gt.settled(2.5)  # one map_update_interval
    assert map_pose()[:2] == pytest.approx(compose(to_map, truth)[:2], abs=0.05)
    meta_sub.unregister()
    basename = str(tmp_path / "demo_store_mapped")
    saver = spawn(["rosrun", "advanrobot_sim", "map_saver", "-f", basename], name="map_saver")
    wait_for(lambda: not saver.running(), 30, what="map_saver to finish")
    assert saver.returncode() == 0, saver.log_tail()
    text = (tmp_path / "demo_store_mapped.yaml").read_text()
    assert text.startswith(f"image: {basename}.pgm\n") and "mode" not in text   # map_saver.cpp's YAML
    # simulation only: beside it, the map frame's pose in the world (the start pose), for the amcl stand-in
    assert read_frame_record(basename + ".yaml") == pytest.approx(start, abs=0.02)
    built = load_map(basename + ".yaml")
    assert built.width % 32 == 0 and built.height % 32 == 0
    truth = map_from_world(load_world("demo_store"))
    rows, cols = np.mgrid[0:truth.height, 0:truth.width]
    wx, wy = truth.cell_to_world(rows, cols)
    c, s = math.cos(to_map[2]), math.sin(to_map[2])
    x, y = to_map[0] + c * wx - s * wy, to_map[1] + s * wx + c * wy
    # gmapping's cell i is centred on origin + i * resolution
    r = np.floor((y - built.origin[1]) / built.resolution + 0.5).astype(int)
    c = np.floor((x - built.origin[0]) / built.resolution + 0.5).astype(int)
    inside = (r >= 0) & (r < built.height) & (c >= 0) & (c < built.width)
    values = np.full(truth.grid.shape, -1)
    values[inside] = built.grid[r[inside], c[inside]]
    seen = values >= 0
    floor = truth.grid == 0
    agree = ((values[seen] >= 50) == (truth.grid[seen] >= 50)).mean()
    # with one cell of tolerance both ways: a laser hit on a surface lying on a cell border lands in either cell,
    # a beam grazing a rack's edge carves the partly covered border cell free, and the turned grid resamples
    from scipy import ndimage

    near_occ = ndimage.binary_dilation(truth.grid >= 50)
    near_free = ndimage.binary_dilation(truth.grid < 50)
    near_agree = np.where(values[seen] >= 50, near_occ[seen], near_free[seen]).mean()
    print(f"demo_store mapping: {seen[floor].mean():.1%} of the floor mapped; {agree:.1%} of mapped cells agree "
          f"({near_agree:.1%} within one cell)")
    assert near_agree > 0.98
    assert seen[floor].mean() > 0.5
    assert agree > 0.9
