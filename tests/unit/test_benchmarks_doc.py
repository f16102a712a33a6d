"""tools/benchmarks.py dates each result by when it was measured, not by when the file was checked out."""
import importlib.util
import json
import os
import pathlib
import subprocess
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _tool():
    spec = importlib.util.spec_from_file_location("benchmarks_doc", ROOT / "tools" / "benchmarks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_result_with_its_own_time_is_dated_by_it(tmp_path):
    path = tmp_path / "x.json"
    path.write_text(json.dumps({"when": "2026-12-14T01:53:25"}))
    assert _tool()._measured_at(str(path), {"when": "2026-12-14T01:53:25"}) == "2026-12-14 01:53 UTC"


def test_a_committed_result_is_dated_by_its_commit_not_by_the_checkout():
    tool = _tool()
    path = ROOT / "out" / "bench" / "nav.json"
    os.utime(path)  # what a fresh clone does to every file
    when = tool._measured_at(str(path), {})
    changed = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--", str(path)],
                             capture_output=True, text=True, check=True).stdout.strip()
    stamp = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%ct", "--", str(path)],
                           capture_output=True, text=True, check=True).stdout.strip()
    if changed or not stamp:
        pytest.skip("out/bench/nav.json is modified or not committed in this checkout")
    assert when == time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(int(stamp)))


def test_an_uncommitted_result_without_a_time_is_dated_by_its_file(tmp_path):
    path = tmp_path / "fresh.json"
    path.write_text("{}")
    os.utime(path, (1797500000, 1797500000))
    assert _tool()._measured_at(str(path), {"when": "not a time"}) == "2026-12-17 09:33 UTC"


def test_the_demo_section_is_written_whole_from_the_demo_summary(tmp_path, monkeypatch):
    """The per-zone table comes from demo.json's zone_items (make bench-demo), so nobody edits the section by hand."""
    tool = _tool()
    summary = {"world": "demo_store", "nav": "standins", "items": 900, "duration_sim_s": 700.0, "distance_m": 25.0,
               "effective_speed_mps": 0.035, "wall_s": 220.0, "when": "2026-12-20T07:00:00",
               "accuracy": {"zone_1": 1.0, "zone_2": 299 / 300},
               "zone_items": {"zone_1": {"ground_truth": 300, "identified": 300, "other_zones": 473},
                              "zone_2": {"ground_truth": 300, "identified": 299, "other_zones": 595}},
               "location": {"tags": 300, "error_mean": {"mean_m": 0.91, "p95_m": 2.23}},
               "localization_error": {"n": 500, "mean_m": 0.034, "p95_m": 0.08}}
    (tmp_path / "demo.json").write_text(json.dumps(summary))
    monkeypatch.setattr(tool, "OUT", str(tmp_path))
    title, text = tool.demo_section()
    assert title == "make demo" and "(2026-12-20 07:00 UTC, navigation standins)" in text
    assert "| zone_1 | 773 | 300 of 300 | 473 | 100.00 |" in text
    assert "| zone_2 | 894 | 299 of 300 | 595 | 99.67 |" in text
    assert "mean error 0.91 m, p95 2.23 m" in text and "mean 0.034 m, p95 0.080 m" in text
