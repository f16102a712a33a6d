"""The demo's location ground truth is in the frame of the robot's map (gmapping's: the start pose), where the
bag's antenna poses are; written in the world frame, every estimate was off by the start pose (1.25 m on
demo_store, issue 21)."""
import csv
import math
import types

import pytest

from advanrobot_bringup.demo import ground_truth_files


def _world():
    items = [types.SimpleNamespace(epc=f"E{i}", zone="z", x=1.0 + i, y=2.0, z=0.5, block=f"b{i}", reference=i == 0)
             for i in range(3)]
    return types.SimpleNamespace(items=items)


def _rows(path):
    with open(path) as f:
        return {r["epc"]: r for r in csv.DictReader(f)}


def test_location_ground_truth_is_in_the_map_frame_and_zones_stay_in_the_world(tmp_path):
    zone_csv, loc_csv, refs = ground_truth_files(_world(), tmp_path, 0.1, 1, map_in_world=(0.6, 1.1, math.pi / 2))
    assert refs == {"E0"}
    loc = _rows(loc_csv)
    # world (1, 2) seen from a frame at (0.6, 1.1) turned +90 degrees: (0.9, -0.4)
    assert (float(loc["E0"]["x"]), float(loc["E0"]["y"])) == pytest.approx((0.9, -0.4), abs=1e-4)
    assert float(loc["E2"]["z"]) == 0.5 and loc["E0"]["reference"] == "1" and loc["E1"]["reference"] == "0"
    zones = _rows(zone_csv)
    assert (float(zones["E0"]["x"]), float(zones["E0"]["y"])) == (1.0, 2.0)   # the assessment's, by zone


def test_without_a_measured_map_frame_the_world_frame_is_kept(tmp_path):
    _, loc_csv, _ = ground_truth_files(_world(), tmp_path, 0.1, 1)
    assert (float(_rows(loc_csv)["E1"]["x"]), float(_rows(loc_csv)["E1"]["y"])) == (2.0, 2.0)
