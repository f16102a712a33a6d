"""The offline packages install with pip into a venv WITHOUT ROS and work there (issue 18).

`python -m venv` without system site packages (so no catkin_pkg, rospy or Debian numpy), `pip install
src/inventory_assessment src/rfid_location` (pip may download from PyPI; its cache makes later runs quick), then
each command's --help and one small real command on a bag written here. Once with Debian's Python 3.11 and once
with a Python 3.8 (ROS Noetic's), pinned by constraints-py38.txt, when this machine has one.
"""
import glob
import os
import shutil
import subprocess
import sys

import pytest

TOP = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))


def _python38():
    found = [os.environ.get("PYTHON38", "")]
    found += sorted(glob.glob(os.path.expanduser("~/.pyenv/versions/3.8.*/bin/python3.8")))
    found += ["/usr/bin/python3.8", "/usr/local/bin/python3.8"]
    return next((p for p in reversed(found) if p and os.access(p, os.X_OK)), None)


def _clean_env(tmp):
    """No ROS, no workspace: only PATH, HOME and pip's own settings."""
    env = {k: v for k, v in os.environ.items() if k.startswith("PIP_")}
    env.update(PATH="/usr/bin:/bin", HOME=os.environ.get("HOME", str(tmp)), MPLBACKEND="Agg", LC_ALL="C.UTF-8")
    return env


def _run(argv, env, timeout, cwd=None):
    r = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=timeout, cwd=cwd)
    assert r.returncode == 0, f"{' '.join(argv)}: exit {r.returncode}\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
    return r.stdout


def _inputs(tmp):
    """A small synthetic bag + ground truth (rfid_location's generator, in this interpreter)."""
    from rfid_location.synthetic import SyntheticConfig, write_synthetic_bag

    bag, gt = str(tmp / "run.bag"), str(tmp / "gt.csv")
    write_synthetic_bag(bag, gt, SyntheticConfig(racks=1, columns=2, shelf_heights=(0.3,), items_per_block=3,
                                                 misplaced=0), seed=3)
    return bag, gt


INTERPRETERS = [pytest.param("/usr/bin/python3", id="debian-python3"), pytest.param("py38", id="python3.8")]


@pytest.mark.slow
@pytest.mark.skip_py38_layer(reason="the venvs are made with the interpreters named here (Debian's 3.11 and a 3.8), "
                             "never with the one running pytest: the 3.11 layer runs exactly the same")
@pytest.mark.timeout(600)
@pytest.mark.parametrize("python", INTERPRETERS)
def test_pip_install_without_ros_and_run(tmp_path, python):
    constraints = []
    if python == "py38":
        python = _python38()
        if python is None:
            pytest.skip("no Python 3.8 interpreter on this machine (set PYTHON38)")
        constraints = ["-c", os.path.join(TOP, "constraints-py38.txt")]
    env = _clean_env(tmp_path)
    venv = tmp_path / "venv"
    _run([python, "-m", "venv", str(venv)], env, 120)
    py = str(venv / "bin" / "python")
    # copies: setuptools writes build/ and *.egg-info next to the sources it builds
    skip = shutil.ignore_patterns("build", "*.egg-info", "__pycache__", "test", "docs")
    pkgs = [shutil.copytree(os.path.join(TOP, "src", p), str(tmp_path / "src" / p), ignore=skip)
            for p in ("inventory_assessment", "rfid_location")]
    _run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check", *pkgs, *constraints], env, 480)
    probe = _run([py, "-c", "import importlib.util as u, sys; print(sys.version_info[:2], [m for m in "
                  "('catkin_pkg', 'rospy', 'genpy', 'advanrobot_msgs') if u.find_spec(m)])"], env, 60)
    assert probe.strip().endswith("[]"), probe  # truly without ROS
    ia, rl = str(venv / "bin" / "inventory-assessment"), str(venv / "bin" / "rfid-location")
    assert "usage: inventory-assessment" in _run([ia, "--help"], env, 60)
    assert "usage: rfid-location" in _run([rl, "--help"], env, 60)

    bag, gt = _inputs(tmp_path)
    out = _run([ia, "assess", "--robot-bag", f"A={bag}", "--out", str(tmp_path / "ia"), "--no-plots"], env, 120)
    assert "report:" in out and os.path.getsize(tmp_path / "ia" / "report.html") > 500
    out = _run([rl, "cluster", bag, "--ground-truth", gt, "--quiet", "--out-dir", str(tmp_path / "rl")], env, 120)
    assert "membership" in out and os.path.isfile(tmp_path / "rl" / "clusters.csv")
    r = subprocess.run([ia, "assess", "--robot-bag", str(tmp_path / "none.bag"), "--out", str(tmp_path / "x")],
                       env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert sys.version_info >= (3, 8)
