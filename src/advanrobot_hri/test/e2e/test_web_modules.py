"""The page's pure modules (validation, reconnection backoff) under Node's own test runner: no browser, no ROS.

The JavaScript tests live next to the page (src/advanrobot_hri/web/test/*.test.mjs); this runs them in the suite.
"""
import pathlib
import shutil
import subprocess

import pytest

WEB = pathlib.Path(__file__).resolve().parents[2] / "web"


@pytest.mark.skipif(shutil.which("node") is None, reason="Node.js is installed by make setup (Debian nodejs)")
def test_page_modules_pass_their_node_tests():
    tests = sorted(str(p) for p in (WEB / "test").glob("*.test.mjs"))
    assert tests, f"no JavaScript tests under {WEB / 'test'}"
    run = subprocess.run(["node", "--test", *tests], capture_output=True, text=True, timeout=120, cwd=WEB)
    assert run.returncode == 0, f"node --test failed:\n{run.stdout[-4000:]}\n{run.stderr[-2000:]}"
    assert "# fail 0" in run.stdout
