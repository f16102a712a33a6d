"""Issue 21 (Frames): a recognition where gmapping's map frame is not the world's, then a mission in that map.

The simulated robot starts at zone 1's start of demo_store, turned by 0.5 rad (the odometry starts there, so the
gmapping stand-in's map frame does too, as slam_gmapping's). site.yaml is written before any map (names, codes,
products; no poses). The mission manager's recognition of zone 1 (the scripted operator drives, steering on what it
sees: the simulator's truth) records the zone's start and end from tf in the map's frame; then map_server + amcl +
move_base stand-ins serve that map, and a mission of zone 1 must reach its waypoints and end and read its items.
"""
import math

import pytest

from tests.harness.plugin import wait_for
from tests.integration.missions.conftest import ROOT

START = (0.6, 1.1, 0.5)   # zone 1's start (world frame), turned
SIM_ARGS = ["world:=demo_store", "nav:=none", "rtf:=10", "laser_rate:=10", "camera_rate:=2", "readers:=reader_1",
            f"start_pose:=[{START[0]}, {START[1]}, {START[2]}]"]
ZONE_1_ROUTE = [[4.35, 1.1], [8.1, 1.1], [8.1, 2.7, math.pi]]   # ends facing zone 2's code (world frame)
BACK = [[0.6, 2.7], [0.6, 1.1, 0.5]]


@pytest.mark.slow
def test_recognition_in_gmappings_frame_then_a_mission_in_that_map(ros_client, stack, tmp_path):
    import actionlib
    import yaml

    from advanrobot_msgs.msg import MissionAction, MissionGoal, RecognitionAction, RecognitionGoal
    from advanrobot_sim.se2 import compose, inverse

    site = tmp_path / "demo_store"
    site.mkdir()
    written = yaml.safe_load((ROOT / "src/advanrobot_sim/sites/demo_store/site.yaml").read_text())
    for zone in written["zones"]:   # the deployment order: site.yaml before any map, so no poses
        for key in ("start", "end", "marker"):
            zone.pop(key)
    (site / "site.yaml").write_text(yaml.safe_dump(written, sort_keys=False))
    stack.site_dir = site
    mapping = stack.simulated_recognition(SIM_ARGS)

    recognition = actionlib.SimpleActionClient("recognition", RecognitionAction)
    assert recognition.wait_for_server(ros_client.Duration(30))
    stages = []
    recognition.send_goal(RecognitionGoal(zone="zone_1"), feedback_cb=lambda fb: stages.append(fb.stage))
    # the operator drives once the page says the zone is being mapped (its start pose is recorded by then)
    wait_for(lambda: "MAPPING" in stages, 30, what="the recognition mapping")
    stack.drive(ZONE_1_ROUTE, "operator_zone_1")
    assert recognition.wait_for_result(ros_client.Duration(120)), "the recognition did not end at zone 2's code"
    result = recognition.get_result()
    assert recognition.get_state() == actionlib.GoalStatus.SUCCEEDED and result.success, result.message
    zone_dir = site / "zones" / "zone_1"
    poses = yaml.safe_load((zone_dir / "poses.yaml").read_text())
    map_meta = yaml.safe_load((zone_dir / "map.yaml").read_text())
    assert map_meta["image"] == "map.pgm"
    # the poses are in the map's frame: the start at its origin, the end where zone 2's code is, seen from START
    assert math.dist(poses["start"][:2], (0.0, 0.0)) < 0.05 and abs(poses["start"][2]) < 0.03
    end_in_map = compose(inverse(START), (8.1, 2.7, math.pi))
    assert math.dist(poses["end"][:2], end_in_map[:2]) < 0.3, (poses["end"], end_in_map)
    assert abs(math.remainder(poses["end"][2] - end_in_map[2], 2 * math.pi)) < 0.2
    waypoints = yaml.safe_load((zone_dir / "waypoints.yaml").read_text())["waypoints"]
    assert math.dist((waypoints[0]["x"], waypoints[0]["y"]), (0.0, 0.0)) < 0.2   # the profiler, in the same frame
    stack.drive(BACK, "operator_back")
    mapping.stop()

    stack.spawn(["roslaunch", "advanrobot_sim", "navigation.launch", f"map_file:={zone_dir / 'map.yaml'}"],
                name="navigation")
    stack.spawn(["rosrun", "goal_dispatcher", "goal_dispatcher", "_average_speed_mps:=0.25", "_timeout_factor:=2.5",
                 "_timeout_margin_s:=20.0", "_move_base_wait_s:=60.0"], name="goal_dispatcher")
    stack.spawn(["rosrun", "rfid_driven_nav", "rfid_driven_nav", f"_store_dir:={tmp_path / 'nav_store'}",
                 "_max_twist_s:=4.0", "_cooldown_s:=4.0"], name="rfid_driven_nav")
    for service in ("/change_map", "/rfid_driven_nav/activate", "/rfid_driven_nav/reset"):
        ros_client.wait_for_service(service, timeout=60)
    mission = actionlib.SimpleActionClient("mission", MissionAction)
    assert mission.wait_for_server(ros_client.Duration(30))
    mission.send_goal(MissionGoal(start_zone="zone_1", zones=["zone_1"]))
    assert mission.wait_for_result(ros_client.Duration(600)), "the mission did not end"
    outcome = mission.get_result()
    assert mission.get_state() == actionlib.GoalStatus.SUCCEEDED, outcome.message
    (zone,) = outcome.zones
    assert zone.status == "SUCCEEDED", zone.message
    assert zone.waypoints_skipped <= 0.1 * zone.waypoints_total, zone.message
    from advanrobot_sim.world import load_world

    truth = sum(1 for item in load_world("demo_store").items if item.zone == "zone_1")
    print(f"frames: zone_1 {zone.items_own} of its {truth} items, {zone.waypoints_reached} waypoints reached, "
          f"{zone.waypoints_skipped} skipped; {zone.message}")
    assert zone.items_own >= 0.8 * truth, (zone.items_own, truth)
