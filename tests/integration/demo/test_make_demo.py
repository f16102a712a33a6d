"""Issue 11, "Done when": the main job end to end, as `make demo` runs it on a clean clone.

The demo starts its own private master (not the harness's), so this test only runs it as a subprocess and checks
what a newcomer would see: exit 0, every process gone, at least 99 % accuracy in every zone of demo_store, a summary
with location errors, and a report that headless Chromium renders with that summary.
"""
import json
import os
import shutil
import subprocess
import sys

import psutil
import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def _demo_processes(out_dir):
    """Processes whose command line names the demo's output folder (its master, roslaunch and nodes)."""
    found = []
    for p in psutil.process_iter(["pid", "cmdline"]):
        cmd = " ".join(p.info.get("cmdline") or [])
        if str(out_dir) in cmd and p.pid != os.getpid():
            found.append((p.pid, cmd[:160]))
    return found


def _tracked_state():
    """`git status` of the tracked files and a hash of their diff: equal before and after means nothing changed."""
    top = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    run = [subprocess.run(cmd, cwd=top, capture_output=True, text=True, check=True).stdout
           for cmd in (["git", "status", "--porcelain", "--untracked-files=no"], ["git", "diff", "HEAD"])]
    return run[0], hash(run[1])


@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is installed by make setup")
def test_make_demo_end_to_end(tmp_path):
    out = tmp_path / "demo"
    env = {k: v for k, v in os.environ.items() if not k.startswith("ROS_MASTER")}
    tracked = _tracked_state()
    # the demo's defaults, as `make demo` runs it: nothing may be written outside --out (issue 20: a user's clone
    # stays clean after the main command; out/bench/demo.json is `make bench-demo`'s)
    proc = subprocess.run([sys.executable, "-m", "advanrobot_bringup.demo", "--out", str(out)],
                          env=env, capture_output=True, text=True, timeout=1500)
    log = proc.stdout[-4000:] + proc.stderr[-4000:]
    assert proc.returncode == 0, log
    assert _tracked_state() == tracked, f"the demo changed tracked files: {_tracked_state()[0]}"
    assert "== advanrobot demo on demo_store: summary" in proc.stdout
    assert not _demo_processes(out), _demo_processes(out)
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["accuracy"]) == {"zone_1", "zone_2", "zone_3"}
    for zone, accuracy in summary["accuracy"].items():
        assert accuracy >= 0.99, (zone, accuracy, log)
    assert summary["location"]["error_mean"]["n"] > 0
    report = out / "report.html"
    dom = subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                          "--disable-background-networking", "--disable-component-update", "--disable-sync",
                          f"--user-data-dir={tmp_path / 'chromium'}", "--dump-dom", report.as_uri()],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    assert 'id="summary"' in dom
    for zone in ("zone_1", "zone_2", "zone_3"):
        assert f"<td>{zone}</td><td>300</td>" in dom
