"""The demo's HTML report renders in headless Chromium and shows the summary (issue: the report opens).

The whole demo runs through `make demo`; tests/integration/missions/test_demo_store.py covers the same
pipeline (recognition, mission, database, bag). Here the report writer is fed a known result.
"""
import shutil
import subprocess
import types

import pytest

from advanrobot_bringup.demo import write_report


def _accuracy(zone, gt, found, other=0):
    return types.SimpleNamespace(zone=zone, ground_truth=gt, identified=found, accuracy=found / gt,
                                 missed=["E"] * (gt - found), out_of_scope=other)


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is installed by make setup")
def test_report_renders_with_the_summary(tmp_path):
    world = types.SimpleNamespace(name="demo_store")
    result = types.SimpleNamespace(task_id=4, items=896, duration=734.0, distance=25.2)
    accuracy = {"zone_1": _accuracy("zone_1", 300, 299, 120), "zone_3": _accuracy("zone_3", 300, 297, 4)}
    location = {"tags": 300, "error_mean": {"n": 300, "mean_m": 0.98, "p95_m": 1.86}}
    rows = [{"first_seen": 10.0 + i, "epc": f"E{i}"} for i in range(50)]
    durations = {"v_eff": 0.034, "recognition_wall_s": 233.0, "total_wall_s": 824.0}
    report = write_report(tmp_path, world, result, accuracy, location, rows, durations)
    assert (tmp_path / "items_over_time.png").stat().st_size > 1000
    dom = subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                          "--disable-background-networking", "--disable-component-update", "--disable-sync",
                          f"--user-data-dir={tmp_path / 'chromium'}", "--dump-dom", report.as_uri()],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    assert 'id="summary"' in dom
    # percent under a [%] header; other zones' items apart from the zone's own (zone_result)
    assert "<th>accuracy [%]</th>" in dom
    assert "<td>zone_1</td><td>300</td><td>299</td><td>99.67</td><td>1</td><td>120</td>" in dom
    assert "<td>zone_3</td><td>300</td><td>297</td><td>99.00</td><td>3</td><td>4</td>" in dom
    assert "mean 3D error 0.98 m" in dom
