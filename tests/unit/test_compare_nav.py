"""bench/nav/compare_nav.py reads demo run folders (also a failed run's) and puts them side by side (issue 21)."""
import importlib.util
import json
import math
import pathlib

import pytest

from advanrobot_bringup import navtrace

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _tool():
    spec = importlib.util.spec_from_file_location("compare_nav", ROOT / "bench" / "nav" / "compare_nav.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _zone(name, status, items, skipped):
    return {"zone": name, "selected": True, "status": status, "items": items, "items_raw": items,
            "waypoints_total": 7, "waypoints_reached": 7 - skipped, "waypoints_passed": 0,
            "waypoints_skipped": skipped, "duration_s": 100.0, "distance_m": 10.0, "message": ""}


def _run(folder, nav, origin, zones, amcl_offset, summary=None):
    folder.mkdir()
    truth = [(2.0 + 0.1 * i, 1.0, 0.0) for i in range(20)]
    # amcl's poses in the map frame: the truth moved into the map frame, off by amcl_offset along x
    rows = []
    for i, p in enumerate(truth):
        m = navtrace.compose(navtrace.inverse(origin), p)
        rows.append({"t": float(i), "amcl_x": m[0] + amcl_offset, "amcl_y": m[1], "amcl_yaw": m[2],
                     "truth_x": p[0], "truth_y": p[1], "truth_yaw": p[2]})
    navtrace.write_trace(folder / "nav_trace.csv", rows)
    mission = {"status": 3, "message": "done", "items": sum(z["items"] for z in zones), "duration_s": 600.0,
               "distance_m": 80.0, "zones": zones}
    (folder / "nav.json").write_text(json.dumps({"nav": nav, "map_in_world": list(origin),
                                                 "localization_error": {}, "mission": mission}))
    if summary is not None:
        (folder / "summary.json").write_text(json.dumps(summary))


def test_side_by_side_of_a_finished_and_a_failed_run(tmp_path):
    tool = _tool()
    _run(tmp_path / "standins", "standins", (0.0, 0.0, 0.0), [_zone("zone_1", "SUCCEEDED", 300, 0)], 0.0,
         summary={"accuracy": {"zone_1": 1.0}})
    # the real run's map frame starts at the robot's start pose (gmapping); amcl 0.1 m off in x of the map,
    # which the map's yaw of 90 deg turns into y of the world
    _run(tmp_path / "real", "real", (2.0, 1.0, math.pi / 2), [_zone("zone_1", "FAILED", 12, 7)], 0.1)
    runs = [tool.load_run(tmp_path / "standins"), tool.load_run(tmp_path / "real")]
    assert runs[0]["localization_error"]["mean_m"] == pytest.approx(0.0, abs=1e-3)
    assert runs[1]["localization_error"]["mean_m"] == pytest.approx(0.1, abs=1e-3)
    assert runs[1]["completed"] is False and runs[0]["completed"] is True
    text = "\n".join(tool.table(runs))
    assert "zone_1 outcome" in text and "SUCCEEDED" in text and "FAILED" in text
    assert "300 (100.0 %)" in text
    assert "7 of 7 (reached 0, passed 0)" in text
    assert tool.main([str(tmp_path / "standins"), str(tmp_path / "real"), "--json", str(tmp_path / "c.json")]) == 0
    assert [r["nav"] for r in json.loads((tmp_path / "c.json").read_text())] == ["standins", "real"]


def test_a_folder_that_is_no_demo_run_is_named(tmp_path):
    with pytest.raises(SystemExit, match="has no nav.json"):
        _tool().load_run(tmp_path)
