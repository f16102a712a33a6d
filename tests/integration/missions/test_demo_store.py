"""Issue 6 end to end in the simulated demo_store: recognition of the three zones by a scripted operator, then a
mission with the second zone not selected, through the task manager, against the simulator and its navigation
stand-ins, goal_profiler, goal_dispatcher and rfid_driven_nav.

Recognition (sim.launch nav:=none + mapping.launch): the task manager runs one RECOGNITION task per zone while the
scripted operator (tests.integration.waypoints.scripted_operator) drives /cmd_vel; zones 1 and 2 end by themselves at
the next zone's QR code, zone 3 (closed by no code) is finished by the operator (cancel). Then the mapping stand-ins
make way for navigation.launch on zone 1's map, and an INVENTORY task of zones 1 and 3 runs from zone 1's marker.
"""
import json
import math
import threading

import pytest

from tests.harness.plugin import wait_for
from tests.integration.missions.conftest import ROOT, task_client

SIM_ARGS = ["world:=demo_store", "nav:=none", "rtf:=10", "laser_rate:=10", "camera_rate:=2", "readers:=reader_1"]
RECOGNITION, INVENTORY = 0, 1
ROUTES = {  # zone -> operator route (the zone ends facing the next zone's marker, site.yaml)
    "zone_1": [[4.35, 1.1], [8.1, 1.1], [8.1, 2.7, math.pi]],
    "zone_2": [[0.6, 2.7], [0.6, 4.3, 0.0]],
    "zone_3": [[8.1, 4.3, 0.0]],
}
BACK_TO_ZONE_1 = [[0.6, 4.3], [0.6, 1.1, 0.0]]
DISPATCH = ["_average_speed_mps:=0.25", "_timeout_factor:=2.5", "_timeout_margin_s:=20.0", "_move_base_wait_s:=60.0"]
NAV = ["_max_twist_s:=4.0", "_cooldown_s:=4.0"]
ZONE_3_NAV = {"th_twist": 3.0, "th_journey": 1.0}   # rfid_driven_nav's own defaults are (1, 0)


class Recorder:
    """Collects the messages of one topic."""

    def __init__(self, rospy, topic, msg_type):
        self.msgs, self._lock = [], threading.Lock()
        self._sub = rospy.Subscriber(topic, msg_type, self._on, queue_size=50)

    def _on(self, msg):
        with self._lock:
            self.msgs.append(msg)

    def close(self):
        self._sub.unregister()


@pytest.mark.slow
def test_demo_store_recognition_then_mission_with_zone_2_crossed(ros_client, stack, tmp_path):
    import actionlib
    import rosbag
    import yaml

    from advanrobot_msgs.msg import (
        MissionActionFeedback,
        MissionActionResult,
        NavControlState,
        RecognitionActionFeedback,
        TaskGoal,
    )

    site = tmp_path / "demo_store"
    site.mkdir()
    site_data = yaml.safe_load((ROOT / "src/advanrobot_sim/sites/demo_store/site.yaml").read_text())
    for zone in site_data["zones"]:   # zone 3 is set up with its own pair (§5.2.3: per place), applied by the mission
        if zone["name"] == "zone_3":
            zone["rfid_nav"] = ZONE_3_NAV
        if zone["name"] == "zone_1":   # its pair is chosen by the per-zone tuner; no history yet: (1,0)
            zone["tune_thresholds"] = True
    (site / "site.yaml").write_text(yaml.safe_dump(site_data, sort_keys=False))
    stack.site_dir = site
    mapping = stack.simulated_recognition(SIM_ARGS)
    stack.task_manager()
    client = task_client(ros_client)

    # ---- recognition, one task per zone
    for zone, route in ROUTES.items():
        stages = Recorder(ros_client, "/recognition/feedback", RecognitionActionFeedback)
        client.send_goal(TaskGoal(type=RECOGNITION, start_zone=zone, zones=[zone], requested_by="operator"))
        wait_for(lambda: any(f.feedback.stage == "MAPPING" for f in stages.msgs), 60,  # noqa: B023
                 what=f"recognition of {zone} mapping")
        stages.close()
        stack.drive(route, f"operator_{zone}")
        if zone == "zone_3":   # closed by no code in this site: the operator finishes it
            client.cancel_goal()
        assert client.wait_for_result(ros_client.Duration(120)), f"recognition of {zone} did not end"
        result = client.get_result()
        assert result.outcome == "SUCCEEDED", (zone, result.message)
        assert f"{zone}: " in result.message and "waypoints" in result.message
    state = yaml.safe_load((site / "site_state.yaml").read_text())
    for zone in ROUTES:
        assert (site / "zones" / zone / "map.yaml").is_file() and (site / "zones" / zone / "map.pgm").is_file()
        saved = yaml.safe_load((site / "zones" / zone / "waypoints.yaml").read_text())
        assert saved["zone"] == zone and len(saved["waypoints"]) >= 2
        assert state["zones"][zone]["mapped_at"]
    stack.drive(BACK_TO_ZONE_1, "operator_back")
    mapping.stop()

    # ---- the mission: zone 1 and zone 3 inventoried, zone 2 crossed
    stack.spawn(["roslaunch", "advanrobot_sim", "navigation.launch", f"map_file:={site}/zones/zone_1/map.yaml"],
                name="navigation")
    stack.spawn(["rosrun", "goal_dispatcher", "goal_dispatcher", *DISPATCH], name="goal_dispatcher")
    stack.spawn(["rosrun", "rfid_driven_nav", "rfid_driven_nav", f"_store_dir:={tmp_path / 'nav_store'}", *NAV],
                name="rfid_driven_nav")
    for service in ("/change_map", "/rfid_driven_nav/activate", "/rfid_driven_nav/reset"):
        ros_client.wait_for_service(service, timeout=60)
    missions = Recorder(ros_client, "/mission/result", MissionActionResult)
    progress = Recorder(ros_client, "/mission/feedback", MissionActionFeedback)
    nav_states = Recorder(ros_client, "/rfid_nav/state", NavControlState)
    client.send_goal(TaskGoal(type=INVENTORY, start_zone="zone_1", zones=["zone_1", "zone_3"], requested_by="op"))
    assert client.wait_for_result(ros_client.Duration(900)), "the mission did not end"
    result = client.get_result()
    assert result.outcome == "SUCCEEDED", result.message
    assert client.get_state() == actionlib.GoalStatus.SUCCEEDED
    wait_for(lambda: missions.msgs, 10, what="the mission result")
    summary = missions.msgs[-1].result
    missions.close()
    # zone 3's own pair was in force while it was inventoried, and the defaults were back after the mission
    zone_3_dispatch = [f.header.stamp.to_sec() for f in progress.msgs
                       if f.feedback.zone == "zone_3" and f.feedback.stage == "DISPATCH"]
    progress.close()
    assert zone_3_dispatch
    in_zone_3 = [m for m in nav_states.msgs if zone_3_dispatch[0] <= m.header.stamp.to_sec() <= zone_3_dispatch[-1]]
    assert in_zone_3 and all((m.th_twist, m.th_journey) == (3.0, 1.0) for m in in_zone_3)
    wait_for(lambda: (nav_states.msgs[-1].th_twist, nav_states.msgs[-1].th_journey) == (1.0, 0.0), 10,
             what="rfid_driven_nav's own pair restored after the mission")
    nav_states.close()
    assert [(z.zone, z.selected, z.status) for z in summary.zones] == [
        ("zone_1", True, "SUCCEEDED"), ("zone_2", False, "SUCCEEDED"), ("zone_3", True, "SUCCEEDED")]
    assert summary.zones[1].waypoints_total == 0 and summary.zones[0].waypoints_total >= 2
    assert summary.zones[0].items > 0 and summary.zones[2].items > 0
    # zone 1's inventory is recorded for its tuner: the pair it ran and the EPCs read there
    (record,) = (site / "zones" / "zone_1" / "tuning").glob("*.json")
    record = json.loads(record.read_text())
    assert record["pair"] == [1.0, 0.0] and len(record["epcs"]) >= summary.zones[0].items
    assert "thresholds (1,0): no missions recorded yet" in summary.zones[0].message
    assert not (site / "zones" / "zone_3" / "tuning").exists()

    task = stack.query("SELECT * FROM tasks WHERE id = ?", result.task_id)[0]
    assert (task["type"], task["status"], json.loads(task["zones"])) == ("INVENTORY", "SUCCEEDED",
                                                                          ["zone_1", "zone_3"])
    assert task["items"] == result.items > 0 and task["distance"] > 10.0
    # rows carry the zone of the first sighting: zone 3's shelves may be read first from aisle 2 (zone 2)
    rows = stack.query("SELECT zone, x FROM inventories WHERE task_id = ?", result.task_id)
    assert "zone_1" in {r["zone"] for r in rows} and {r["zone"] for r in rows} <= set(ROUTES)
    assert sum(r["x"] is not None for r in rows) >= 0.99 * len(rows)
    history = [(h["type"], h["status"]) for h in stack.query("SELECT type, status FROM tasks ORDER BY id")]
    assert history == [("RECOGNITION", "SUCCEEDED")] * 3 + [("INVENTORY", "SUCCEEDED")]
    with rosbag.Bag(result.bag_file) as bag:
        topics = bag.get_type_and_topic_info().topics
    assert topics["/rfid/reads"].message_count > 0 and "/amcl_pose" in topics and "/tf" in topics
