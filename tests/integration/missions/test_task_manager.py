"""task_manager on top of mission_manager and the fakes: refusal, battery cancel, restart recovery, recognition."""
import os
import signal
import sys

import actionlib

from tests.harness.plugin import wait_for
from tests.integration.missions.conftest import task_client

INVENTORY, RECOGNITION = 1, 0


def _battery(rospy, fraction):
    from sensor_msgs.msg import BatteryState

    pub = rospy.Publisher("/battery_state", BatteryState, queue_size=1, latch=True)
    pub.publish(BatteryState(percentage=fraction))
    return pub


def test_inventory_refuses_a_second_task_and_is_cancelled_on_a_battery_drop(ros_client, stack):
    from sensor_msgs.msg import BatteryState

    from advanrobot_msgs.msg import TaskGoal

    stack.site()
    stack.fake_nav(waypoint_s=0.4)
    stack.mission_manager()
    stack.task_manager()
    battery = _battery(ros_client, 0.9)
    client = task_client(ros_client)
    feedback = []
    client.send_goal(TaskGoal(type=INVENTORY, start_zone="zone_1", zones=["zone_1", "zone_3"], requested_by="test"),
                     feedback_cb=feedback.append)
    wait_for(lambda: any(f.items >= 2 for f in feedback), 30, what="items recorded during the mission")

    second = actionlib.SimpleActionClient("task_manager", __import__("advanrobot_msgs.msg").msg.TaskAction)
    assert second.wait_for_server(ros_client.Duration(10))
    second.send_goal(TaskGoal(type=INVENTORY, start_zone="zone_1", zones=["zone_1"], requested_by="intruder"))
    assert second.wait_for_result(ros_client.Duration(20))
    assert second.get_state() == actionlib.GoalStatus.REJECTED
    refused = second.get_result()
    assert refused.outcome == "REFUSED" and "is running" in refused.message

    battery.publish(BatteryState(percentage=0.1))
    assert client.wait_for_result(ros_client.Duration(30)), "inventory not stopped after the battery drop"
    result = client.get_result()
    assert result.outcome == "CANCELLED" and "low battery: 10% < 20%" in result.message
    assert result.items >= 2 and result.bag_file.endswith(".bag") and os.path.isfile(result.bag_file)

    row = stack.query("SELECT * FROM tasks WHERE id = ?", result.task_id)[0]
    assert (row["status"], row["type"]) == ("CANCELLED", "INVENTORY") and "low battery" in row["result"]
    assert row["items"] == result.items and row["bag"] == result.bag_file
    rows = stack.query("SELECT * FROM inventories WHERE task_id = ?", result.task_id)
    assert len(rows) == result.items and all(r["x"] is not None and r["zone"] for r in rows)
    assert all(r["count"] == 2 and r["best_rssi"] == -52.5 for r in rows)
    assert stack.query("SELECT status, result FROM tasks WHERE requested_by = 'intruder'")[0]["status"] == "REFUSED"
    events = stack.events()
    assert any(e[0] == "dispatch_cancelled" for e in events), events
    assert events[-1] == ["rfid_activate", False]
    assert not any(e[0] == "dispatch" and e[1] == "zone_3" for e in events)

    import rosbag

    with rosbag.Bag(result.bag_file) as bag:
        topics = bag.get_type_and_topic_info().topics
    assert topics["/rfid/reads"].message_count >= 1 and "/tf" in topics and "/amcl_pose" in topics
    battery.unregister()


def test_killing_task_manager_mid_task_leaves_it_interrupted_with_its_data(ros_client, stack):
    from advanrobot_msgs.msg import TaskGoal

    stack.site()
    stack.fake_nav(waypoint_s=0.5)
    stack.mission_manager()
    first = stack.task_manager()
    battery = _battery(ros_client, 0.9)
    client = task_client(ros_client)
    client.send_goal(TaskGoal(type=INVENTORY, start_zone="zone_1", zones=["zone_1"], requested_by="test"))
    wait_for(lambda: stack.query("SELECT COUNT(*) AS n FROM inventories")[0]["n"] >= 2, 30, what="stored reads")
    os.kill(first.pid, signal.SIGKILL)
    wait_for(lambda: not first.running(), 10, what="task_manager to die")
    task = stack.query("SELECT * FROM tasks")[0]
    assert task["status"] == "RUNNING"
    stack.task_manager(name="task_manager_again")
    wait_for(lambda: stack.query("SELECT status FROM tasks WHERE id = ?", task["id"])[0]["status"] == "INTERRUPTED",
             30, what="the task recorded as interrupted after the restart")
    row = stack.query("SELECT * FROM tasks WHERE id = ?", task["id"])[0]
    kept = stack.query("SELECT COUNT(*) AS n FROM inventories WHERE task_id = ?", task["id"])[0]["n"]
    assert row["items"] == kept >= 2 and "partial inventory kept" in row["result"]
    assert row["end"] >= row["start"] and row["bag"]
    battery.unregister()


def test_recognition_task_maps_the_zone(ros_client, stack):
    import yaml

    from advanrobot_msgs.msg import TaskGoal

    site = stack.site(mapped=False)
    # the mapping's robot pose (tf map -> base_footprint): gmapping's map frame, not site.yaml's (zone_1 from (0, 0))
    stack.spawn([*_fake("goal_profiler"), "_pose:=[1.5, -0.5, 0.3]"], name="fake_profiler")
    stack.spawn([*_fake("camera"), "_payload:=ADVANROBOT:test_store:zone_2", "_delay_s:=2.0"], name="fake_camera")
    stack.mission_manager(f"_map_saver_cmd:={sys.executable} -m mission_manager.mock map_saver -f",
                          "_recognition_poll_s:=0.2")
    stack.task_manager()
    client = task_client(ros_client)
    client.send_goal(TaskGoal(type=RECOGNITION, start_zone="zone_1", zones=["zone_1"], requested_by="test"))
    assert client.wait_for_result(ros_client.Duration(60))
    result = client.get_result()
    assert result.outcome == "SUCCEEDED", result.message
    assert "zone_1: 3 waypoints" in result.message
    zone_dir = site / "zones" / "zone_1"
    assert (zone_dir / "map.yaml").is_file() and (zone_dir / "map.pgm").is_file()
    assert yaml.safe_load((zone_dir / "map.yaml").read_text())["image"] == "map.pgm"   # relative: the site can move
    assert yaml.safe_load((zone_dir / "waypoints.yaml").read_text())["zone"] == "zone_1"
    poses = yaml.safe_load((zone_dir / "poses.yaml").read_text())
    assert poses["start"] == [1.5, -0.5, 0.3] and poses["end"] == [1.5, -0.5, 0.3] and poses["frame_id"] == "map"
    state = yaml.safe_load((site / "site_state.yaml").read_text())
    assert state["zones"]["zone_1"]["mapped_at"] and not state["zones"]["zone_2"]["mapped_at"]
    assert stack.query("SELECT status FROM tasks")[0]["status"] == "SUCCEEDED"


def test_halt_in_simulation_is_recorded_not_executed(ros_client, stack):
    from advanrobot_msgs.msg import TaskGoal

    stack.site()
    stack.task_manager()
    client = task_client(ros_client)
    client.send_goal(TaskGoal(type=4, requested_by="test"))
    assert client.wait_for_result(ros_client.Duration(20))
    assert client.get_result().outcome == "SUCCEEDED"
    assert "recorded, not executed (simulation)" in client.get_result().message
    assert stack.query("SELECT type FROM tasks")[0]["type"] == "HALT"


def _fake(what):
    return [sys.executable, "-m", "mission_manager.mock", what]
