"""The calibration scenario's own code on a short stretch (rfid_scenarios: calibration_run, node_nav_config, and
drive_passes under rfid_driven_nav's control), a second of CPU.

test_rfid_calibration.py runs the whole scenario (about a minute) and checks its numbers; it is not run by the
Python 3.8 layer (marker skip_py38_layer), so this is what runs these functions on Python 3.8.
"""
import dataclasses

import pytest

from advanrobot_sim.rfid_scenarios import calibration_run, node_nav_config
from advanrobot_sim.world import Pose2D, load_world


def test_configurations_a_b_c_come_from_the_node_yaml():
    a, b, c = (node_nav_config(x) for x in "ABC")
    assert (a.enabled, b.enabled, c.enabled) == (False, True, True)
    assert (b.twist_enabled, c.twist_enabled) == (False, True)
    # apart from the switches, the three are the shipped yaml
    assert dataclasses.replace(a, enabled=True) == c and dataclasses.replace(b, twist_enabled=True) == c
    assert node_nav_config("C", overrides={"th_twist": 3.0}).th_twist == 3.0
    with pytest.raises(ValueError, match="A, B or C"):
        node_nav_config("D")


@pytest.fixture(scope="module")
def short_aisle():
    """library_aisle with its zone cut to the first 0.6 m and only the items near it."""
    world = load_world("library_aisle")
    zone = world.zone("aisle")
    end_x = zone.start.x + 0.6
    return dataclasses.replace(world, zones=[dataclasses.replace(zone, end=Pose2D(end_x, zone.end.y, zone.end.yaw))],
                               items=[i for i in world.items if i.x < end_x + 1.0])


def test_calibration_run_cruises_in_a_and_stops_to_twist_in_c(short_aisle):
    a = calibration_run("A", 1, passes=1, world=short_aisle)
    c = calibration_run("C", 1, passes=1, world=short_aisle)
    assert (a["scenario"], a["seed"], c["scenario"]) == ("A", 1, "C")
    # A: the control disabled, the base never stops; C: dense tags stop it to twist
    assert a["stops"] == 0 and a["stopped_s"] == 0.0
    assert c["stops"] >= 1 and c["stopped_s"] > 0.0 and c["sim_time_s"] > a["sim_time_s"]
    for r in (a, c):
        assert len(r["accuracy_pct_per_pass"]) == 1 and 0.0 < r["accuracy_pct_per_pass"][0] <= 100.0
        assert r["reads"] == sum(r["reads_per_tag_per_pass"][0].values()) > 0
    assert c["reads"] > a["reads"]   # standing and turning in front of the shelf reads more
