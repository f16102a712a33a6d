"""Issue 21, deliverable 6: `make demo NAV=real` where the real navigation nodes are missing says so plainly,
names what to install and exits non-zero, before it starts anything; a catkin overlay sourced before make is seen.

Both run `make demo NAV=real` as a user types it, in a clean environment (no ROS variables of the shell that runs
the tests, so no overlay with real nodes that a developer may have sourced leaks in).
"""
import os
import subprocess
import sys
import time

import pytest

from advanrobot_bringup import navstack

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SYSTEM_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"


def _clean_env(tmp_path, **extra):
    env = {"PATH": SYSTEM_PATH, "HOME": os.environ.get("HOME", str(tmp_path)), "LANG": "C.UTF-8",
           "ROS_HOME": str(tmp_path / "ros_home")}
    env.update(extra)
    return env


def _missing_here(env):
    """How many real-node entries are missing in that environment, asked the way the demo asks."""
    code = ("from advanrobot_bringup.demo import _has_package, _has_executable\n"
            "from advanrobot_bringup import navstack\n"
            "print(len(navstack.missing_real_nodes(_has_package, _has_executable)))")
    run = subprocess.run([os.path.join(ROOT, "tools", "run"), "python", "-c", code], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=120, check=True)
    return int(run.stdout.strip().splitlines()[-1])


def _make_demo_nav_real(env):
    # -o: the setup stamp counts as up to date (a test never runs the setup: it is the user's `make setup`)
    started = time.monotonic()
    run = subprocess.run(["make", "--no-print-directory", "-C", ROOT, "-o", ".venv/.setup-stamp", "demo",
                          "NAV=real"], env=env, capture_output=True, text=True, timeout=300)
    return run, time.monotonic() - started


def test_make_demo_nav_real_refuses_where_the_real_nodes_are_missing(tmp_path):
    env = _clean_env(tmp_path)
    if _missing_here(env) == 0:
        pytest.skip("the real navigation nodes are installed on this machine: NAV=real runs, nothing to refuse")
    run, took = _make_demo_nav_real(env)
    assert run.returncode != 0, run.stdout + run.stderr
    assert "make demo: FAILED: NAV=real needs the real navigation nodes" in run.stderr, run.stderr
    assert "sudo apt install ros-noetic-navigation ros-noetic-slam-gmapping" in run.stderr
    assert "gmapping (slam_gmapping)" in run.stderr and "amcl (amcl)" in run.stderr
    assert "private ROS master" not in run.stdout, "the demo started before it checked the nodes"
    assert took < 120, took


def _fake_overlay(ws, packages):
    """A catkin workspace as a user's overlay looks to rospack: packages under src/, a setup.bash, .catkin."""
    for pkg, exe in packages:
        d = ws / "src" / pkg
        d.mkdir(parents=True, exist_ok=True)
        (d / "package.xml").write_text(
            f'<?xml version="1.0"?>\n<package format="2"><name>{pkg}</name><version>0.0.0</version>'
            f"<description>fake {pkg}</description><maintainer email='fake@example.com'>fake</maintainer>"
            "<license>BSD</license><buildtool_depend>catkin</buildtool_depend></package>\n")
        if exe:
            (d / "nodes").mkdir(exist_ok=True)
            (d / "nodes" / exe).write_text("#!/bin/sh\nexit 0\n")
            os.chmod(d / "nodes" / exe, 0o755)
    (ws / ".catkin").write_text(str(ws / "src"))
    (ws / "setup.bash").write_text(f'export ROS_PACKAGE_PATH="{ws / "src"}${{ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}}"\n'
                                   f'export CMAKE_PREFIX_PATH="{ws}${{CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}}"\n')


def test_make_demo_nav_real_sees_an_overlay_sourced_before_make(tmp_path):
    env = _clean_env(tmp_path)
    if _missing_here(env) == 0:
        pytest.skip("the real navigation nodes are installed on this machine: NAV=real runs, nothing to refuse")
    ws = tmp_path / "overlay_ws"
    # every real node but amcl: the refusal must then name amcl alone, which it can only if it saw the overlay
    _fake_overlay(ws, [(pkg, exe) for pkg, exe, _apt in navstack.REAL_NODES if pkg != "amcl"])
    env = _clean_env(tmp_path, CMAKE_PREFIX_PATH=str(ws), ROS_PACKAGE_PATH=str(ws / "src"))
    run, _took = _make_demo_nav_real(env)
    assert run.returncode != 0, run.stdout + run.stderr
    assert "these are not installed in this ROS environment: amcl (amcl)." in run.stderr, run.stderr
    assert "(or only ros-noetic-amcl)." in run.stderr


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
