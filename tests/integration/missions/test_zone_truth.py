"""Issue 18: one demo_store mission, the same per-zone numbers in the four places a user looks.

The mission's result (mission_manager's /mission/result), the task database (task_manager's task_zones), the
interface's REST report (advanrobot_hri's server on that database, with its fakes for the rest) and
`inventory-assessment zones` on the database must show, for each zone, exactly the same items read there, own
items, other zones' items, expected, found and accuracy: all four compute them with inventory_assessment.zone_result.

Kept short: no recognition (the zones' maps are the world's shipped map, their waypoints are written here), the
robot starts at zone 1's marker, crosses zone 1 (its readers still read) and inventories zone 2, whose aisle reads
zones 1 and 3's shelves through the racks. The site is demo_store's site.yaml (its `products`) with each zone's
`expected` list written from the world's items, so the accuracy is there to compare too.
"""
import json
import shutil
import sqlite3
import subprocess
import sys
import threading

import pytest

from tests.harness.plugin import wait_for
from tests.integration.missions.conftest import ROOT, task_client

SIM_ARGS = ["world:=demo_store", "nav:=amcl", "rtf:=10", "laser_rate:=10", "camera_rate:=0", "readers:=reader_1"]
INVENTORY = 1
WAYPOINTS = {   # zone -> waypoints along its aisle [x, y, yaw] (the zone ends at the next zone's marker)
    "zone_1": [[2.5, 1.1, 0.0], [4.35, 1.1, 0.0], [6.2, 1.1, 0.0]],
    "zone_2": [[6.2, 2.7, 3.1416], [4.35, 2.7, 3.1416], [2.5, 2.7, 3.1416]],
    "zone_3": [[2.5, 4.3, 0.0], [4.35, 4.3, 0.0], [6.2, 4.3, 0.0]],
}
DISPATCH = ["_average_speed_mps:=0.25", "_timeout_factor:=2.5", "_timeout_margin_s:=20.0", "_move_base_wait_s:=60.0"]
NAV = ["_max_twist_s:=4.0", "_cooldown_s:=4.0"]
COMPARED = ("zone", "selected", "filter", "items_raw", "items_own", "items_other", "expected", "found", "missing",
            "accuracy_pct")


def _site(tmp_path):
    """demo_store's site with each zone mapped (the world's map) and its expected list (the world's items)."""
    import yaml

    from advanrobot_sim.world import load_world

    site = tmp_path / "demo_store"
    data = yaml.safe_load((ROOT / "src/advanrobot_sim/sites/demo_store/site.yaml").read_text())
    world = load_world(str(ROOT / "src/advanrobot_sim/worlds/demo_store.yaml"))
    for zone in data["zones"]:
        name = zone["name"]
        folder = site / "zones" / name
        folder.mkdir(parents=True)
        for f in ("map.yaml", "map.pgm"):
            shutil.copy(ROOT / "src/advanrobot_sim/maps/demo_store" / f, folder / f)
        (folder / "waypoints.yaml").write_text(yaml.safe_dump({"zone": name, "frame_id": "map", "waypoints": [
            {"x": x, "y": y, "yaw": yaw} for x, y, yaw in WAYPOINTS[name]]}))
        (site / f"expected_{name}.csv").write_text(
            "epc\n" + "".join(f"{i.epc}\n" for i in world.items if i.zone == name), encoding="utf-8")
        zone["expected"] = f"expected_{name}.csv"
    (site / "site.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    return site


class LastResult:
    def __init__(self, rospy, topic, msg_type):
        self.msg, self._lock = None, threading.Lock()
        self._sub = rospy.Subscriber(topic, msg_type, self._on, queue_size=5)

    def _on(self, msg):
        with self._lock:
            self.msg = msg

    def close(self):
        self._sub.unregister()


def _from_mission(z):
    """The compared numbers of an advanrobot_msgs/ZoneSummary (-1 / NaN mean none there)."""
    has_ref = z.expected >= 0
    return {"zone": z.zone, "selected": z.selected, "filter": z.filter, "items_raw": z.items_raw,
            "items_own": z.items_own, "items_other": z.items_other, "expected": z.expected if has_ref else None,
            "found": z.found if has_ref else None, "missing": z.expected - z.found if has_ref else None,
            "accuracy_pct": round(z.accuracy, 2) if has_ref else None}


def _from_rest(db_path, task_id, tmp_path):
    from fastapi.testclient import TestClient

    from advanrobot_hri import mock, server

    services = mock.make_services(str(tmp_path / "hri"), db_path=str(db_path))
    client = TestClient(server.create_app(services))
    login = client.post("/api/login", json={"username": "operator", "password": "operator-demo"})
    assert login.status_code == 200, login.text
    report = client.get(f"/api/tasks/{task_id}")
    assert report.status_code == 200, report.text
    return report.json()


@pytest.mark.slow
def test_one_demo_store_mission_shows_the_same_zone_numbers_in_all_four_places(ros_client, stack, tmp_path):
    from advanrobot_msgs.msg import MissionActionResult, TaskGoal
    from inventory_assessment import zone_result

    (tmp_path / "hri").mkdir()
    stack.site_dir = _site(tmp_path)
    sim = stack.spawn(["roslaunch", "advanrobot_sim", "sim.launch", *SIM_ARGS], name="sim_demo_store")
    wait_for(lambda: ros_client.has_param("/use_sim_time") or not sim.running(), 60, what="sim.launch up")
    stack.spawn(["rosrun", "goal_dispatcher", "goal_dispatcher", *DISPATCH], name="goal_dispatcher")
    stack.spawn(["rosrun", "rfid_driven_nav", "rfid_driven_nav", f"_store_dir:={tmp_path / 'nav_store'}", *NAV],
                name="rfid_driven_nav")
    stack.mission_manager("_settle_s:=1.0")
    stack.task_manager()
    for service in ("/change_map", "/rfid_driven_nav/activate", "/rfid_driven_nav/reset"):
        ros_client.wait_for_service(service, timeout=60)
    missions = LastResult(ros_client, "/mission/result", MissionActionResult)
    client = task_client(ros_client)
    client.send_goal(TaskGoal(type=INVENTORY, start_zone="zone_1", zones=["zone_2"], requested_by="op"))
    assert client.wait_for_result(ros_client.Duration(900)), "the mission did not end"
    result = client.get_result()
    assert result.outcome == "SUCCEEDED", result.message
    wait_for(lambda: missions.msg is not None, 10, what="the mission result")
    summary = missions.msg.result
    missions.close()

    # 1. the mission's result
    mission = [_from_mission(z) for z in summary.zones]
    assert [(z["zone"], z["selected"], z["filter"]) for z in mission] == [
        ("zone_1", False, "products"), ("zone_2", True, "products")]
    # 2. the task database
    with sqlite3.connect(stack.db_path) as db:
        database = [{k: r.counts()[k] for k in COMPARED} for r in zone_result.task_zone_results(db, result.task_id)]
    # 3. the interface's REST report of the task
    rest = _from_rest(stack.db_path, result.task_id, tmp_path)
    interface = [{k: z[k] for k in COMPARED} for z in rest["zone_results"]]
    # 4. inventory-assessment on the task database
    cli = subprocess.run([sys.executable, "-m", "inventory_assessment", "zones", "--robot-db", str(stack.db_path),
                          "--task", str(result.task_id), "--json"], capture_output=True, text=True, timeout=120)
    assert cli.returncode == 0, cli.stderr
    assessment = [{k: json.loads(line)[k] for k in COMPARED} for line in cli.stdout.splitlines()]

    assert database == mission
    assert interface == mission
    assert assessment == mission
    assert rest["items_by_zone"] == {z["zone"]: z["items_own"] for z in mission}
    # and the numbers are a zone's stock, not its reads: zone 2 read the other zones' shelves through the racks,
    # and its own items are at most its 300 expected ones
    zone_2 = mission[1]
    assert zone_2["expected"] == 300 and 0 < zone_2["items_own"] <= 300 and zone_2["found"] == zone_2["items_own"]
    assert zone_2["items_other"] > 0 and zone_2["items_raw"] == zone_2["items_own"] + zone_2["items_other"]
    # percent, not a fraction (one reader, reader_1, reads one side of the aisle: about half of zone 2's items)
    assert zone_2["accuracy_pct"] == round(100.0 * zone_2["found"] / zone_2["expected"], 2) > 1.0
