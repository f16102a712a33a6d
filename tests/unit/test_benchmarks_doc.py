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
