"""mission_manager against fakes: a mission over three zones with the second one crossed; zone detection."""
import actionlib

from mission_manager.conversions import array_to_image
from mission_manager.mock import render_qr


def _mission(rospy, start_zone, zones, timeout_s=60):
    from advanrobot_msgs.msg import MissionAction, MissionGoal

    client = actionlib.SimpleActionClient("mission", MissionAction)
    assert client.wait_for_server(rospy.Duration(30))
    feedback = []
    client.send_goal(MissionGoal(start_zone=start_zone, zones=zones), feedback_cb=feedback.append)
    assert client.wait_for_result(rospy.Duration(timeout_s)), "mission did not end"
    return client.get_state(), client.get_result(), feedback


def test_three_zones_second_crossed(ros_client, stack):
    stack.site()
    stack.fake_nav()
    stack.mission_manager()
    state, result, feedback = _mission(ros_client, "zone_1", ["zone_1", "zone_3"])
    assert state == actionlib.GoalStatus.SUCCEEDED, result.message
    events = stack.events()
    assert [e for e in events if e[0] == "dispatch"] == [["dispatch", "zone_1", 3], ["dispatch", "zone_3", 3]]
    maps = [e[1].split("/")[-2] for e in events if e[0] == "change_map"]
    assert maps == ["zone_1", "zone_2", "zone_3"]
    # zone 2: map switched, localised at its start, control disabled, one move_base goal to its end, no dispatch
    i = events.index(next(e for e in events if e[0] == "change_map" and "zone_2" in e[1]))
    j = events.index(next(e for e in events if e[0] == "change_map" and "zone_3" in e[1]))
    assert events[i + 1:j] == [["initialpose", 4.0, 0.0, 0.0], ["rfid_activate", False], ["move_base", 8.0, 0.0, 0.0]]
    assert ["rfid_reset"] in events[:i] and events[-1] == ["rfid_activate", False]
    summaries = [(z.zone, z.selected, z.status, z.waypoints_total, z.waypoints_reached) for z in result.zones]
    assert summaries == [("zone_1", True, "SUCCEEDED", 3, 3), ("zone_2", False, "SUCCEEDED", 0, 0),
                         ("zone_3", True, "SUCCEEDED", 3, 3)]
    assert [z.items for z in result.zones] == [6, 0, 6] and result.items == 12
    assert result.distance > 0.0
    stages = {f.stage for f in feedback}
    assert {"SWITCH_MAP", "LOCALISE", "DISPATCH", "CROSS"} <= stages


def test_skipped_waypoints_flag_the_zone_for_remapping(ros_client, stack):
    import json

    from std_msgs.msg import String

    stack.site()
    stack.fake_nav(skip_every=2)
    stack.mission_manager("_remap_skip_fraction:=0.3")
    state, result, _ = _mission(ros_client, "zone_1", ["zone_1"])
    assert state == actionlib.GoalStatus.SUCCEEDED and result.zones[0].waypoints_skipped == 1
    site = json.loads(ros_client.wait_for_message("mission_manager/site", String, timeout=10).data)
    zone_1 = site["zones"][0]
    assert zone_1["remap_suggested"] and "re-run recognition" in zone_1["remap_reason"]
    assert not site["zones"][1]["remap_suggested"]


def test_mission_with_an_unmapped_zone_is_refused_with_the_reason(ros_client, stack):
    stack.site(mapped=False)
    stack.fake_nav()
    stack.mission_manager()
    state, result, _ = _mission(ros_client, "zone_1", ["zone_2"])
    assert state == actionlib.GoalStatus.ABORTED and "run the recognition" in result.message


def test_detect_zone_service(ros_client, stack):
    from advanrobot_msgs.srv import DetectZone

    stack.site()
    stack.mission_manager()
    detect = ros_client.ServiceProxy("detect_zone", DetectZone)
    cases = [("ADVANROBOT:test_store:zone_2", (0.5, 0.5), 0), ("ADVANROBOT:test_store:zone_2", (0.2, 0.5), 3),
             ("SOMETHING ELSE", (0.5, 0.5), 2), ("", (0.5, 0.5), 1)]
    for payload, centre, status in cases:
        resp = detect(image=array_to_image(render_qr(payload, code_px=120, centre=centre)))
        assert resp.status == status, (payload, centre, resp.message)
        if status in (0, 3):
            assert resp.zone.name == "zone_2" and resp.zone.mapped
        if status == 0:
            assert resp.pose.pose.pose.position.x == 4.0 and resp.pose.header.frame_id == "map"
    # no image in the request and no camera: its own answer
    assert detect().status == 4


def test_a_tuned_zone_climbs_the_ladder_over_missions(ros_client, stack):
    """Issue 4 item 8 through ROS: zone 1 tunes its pair. Missions 1-3 run (1,0) (mission 2 is judged only after
    mission 3, by the tags missions 1 and 3 both read); it missed none, so mission 4 runs two rungs coarser, (4,2).
    The pair reaches rfid_driven_nav's dynamic_reconfigure before the zone is activated, and the mission's end
    puts (1,0) back."""
    import json

    import yaml

    site = stack.site()
    data = yaml.safe_load((site / "site.yaml").read_text())
    data["zones"][0]["tune_thresholds"] = True
    (site / "site.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    stack.fake_nav(0.05, 0.3, 0, "_same_tags:=true", "_tags_per_waypoint:=10")
    stack.mission_manager()
    pairs = []
    for _mission_no in range(4):
        state, result, _ = _mission(ros_client, "zone_1", ["zone_1"])
        assert state == actionlib.GoalStatus.SUCCEEDED, result.message
        pairs.append(result.zones[0].message.split("thresholds ")[1].split(":")[0])
    assert pairs == ["(1,0)", "(1,0)", "(1,0)", "(4,2)"], [z.message for z in result.zones]
    records = sorted((site / "zones" / "zone_1" / "tuning").glob("*.json"))
    assert len(records) == 4
    assert [json.loads(r.read_text())["pair"] for r in records] == [[1.0, 0.0]] * 3 + [[4.0, 2.0]]
    assert all(len(json.loads(r.read_text())["epcs"]) == 30 for r in records)   # 3 waypoints x 10 tags
    events = stack.events()
    configured = [e[1] for e in events if e[0] == "rfid_configure"]
    assert configured == [{"th_twist": 4.0, "th_journey": 2.0}, {"th_twist": 1.0, "th_journey": 0.0}]
    activations = [i for i, e in enumerate(events) if e == ["rfid_activate", True]]
    assert events.index(["rfid_configure", {"th_twist": 4.0, "th_journey": 2.0}]) < activations[-1]
