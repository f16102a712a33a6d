#!/usr/bin/env bash
# The Python 3.8 layer (`make test-py38`, part of `make test`): ROS Noetic robots run Ubuntu 20.04's Python 3.8.
# Builds .venv38 on a Python 3.8 interpreter found on this machine (never downloaded) with the PyPI packages of
# requirements-noetic.txt at the versions of constraints-py38.txt, then runs on it, with Debian's pure-Python ROS
# (rospy, actionlib, rosbag, ...) on the path:
#   - every unit test of every package (the ones needing no ROS master), and
#   - tests/unit/test_node_imports.py: an import of every node executable's modules,
# but not the tests marked skip_py38_layer (no 3.8-specific path, their code runs here through cheaper tests).
# Compiled ROS modules built for Debian's 3.11 cannot load on 3.8: tests/py38/stubs stands in for those (listed in
# README.md). Without a 3.8 interpreter the layer is skipped, loudly; under CI=true that is a failure.
# Usage: tools/test_py38.sh [pytest args]. Exit 0 passed, 3 skipped (no 3.8 and not CI), else failed.
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
say() { printf '==> py38: %s\n' "$*"; }

py38=${PYTHON38:-}
if [ -z "$py38" ]; then
  for cand in "$HOME"/.pyenv/versions/3.8.*/bin/python3.8 /usr/bin/python3.8 /usr/local/bin/python3.8; do
    [ -x "$cand" ] && py38=$cand
  done
fi
if [ -z "$py38" ] || ! "$py38" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 8) else 1)' 2>/dev/null; then
  echo
  echo "!!! py38: SKIPPED the Python 3.8 layer: no Python 3.8 interpreter found (looked at \$PYTHON38,"
  echo "!!!       ~/.pyenv/versions/3.8.*/bin/python3.8, /usr/bin/python3.8, /usr/local/bin/python3.8)."
  echo "!!!       Nothing checked that the product runs on ROS Noetic's Python. Install one (e.g. 'pyenv install 3.8')"
  echo "!!!       or set PYTHON38=/path/to/python3.8."
  if [ "${CI:-}" = true ]; then echo "!!! py38: CI=true: a skipped layer is a failure"; exit 1; fi
  exit 3  # skipped: tools/test.sh reports it as such
fi
say "interpreter $py38 ($("$py38" -c 'import platform; print(platform.python_version())'))"

venv=.venv38
stamp=$(cat constraints-py38.txt requirements-noetic.txt "$0" | sha256sum | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$venv/.stamp" 2>/dev/null)" != "$stamp" ]; then
  say "making $venv (PyPI packages of requirements-noetic.txt + the test tools, pinned by constraints-py38.txt)"
  rm -rf "$venv"
  "$py38" -m venv "$venv" || { echo "py38: could not make $venv with $py38"; exit 1; }
  # (the machine's pip configuration may name find-links folders that do not exist: those warnings are dropped)
  if ! "$venv/bin/python" -m pip install --disable-pip-version-check -q -r requirements-noetic.txt \
      pytest pytest-timeout hypothesis httpx xacro -c constraints-py38.txt > "$venv/pip.log" 2>&1; then
    grep -v "^WARNING: Location" "$venv/pip.log" | tail -20
    echo "py38: pip could not install the 3.8 constraints (PyPI must be reachable); log in $venv/pip.log"; exit 1
  fi
  echo "$stamp" > "$venv/.stamp"
fi

# Debian's pure-Python ROS 1 packages, and only those: the rest of /usr/lib/python3/dist-packages is built for 3.11.
rospy_dir="$venv/ros-python"
rm -rf "$rospy_dir"; mkdir -p "$rospy_dir"
dist=/usr/lib/python3/dist-packages
for m in rospy rosgraph roslib rospkg catkin_pkg genpy genmsg rosgraph_msgs std_msgs std_srvs geometry_msgs \
         nav_msgs sensor_msgs actionlib actionlib_msgs diagnostic_msgs diagnostic_updater dynamic_reconfigure \
         move_base_msgs tf2_msgs tf2_ros tf2_geometry_msgs visualization_msgs rosbag roslz4 roslaunch rosmaster \
         rosparam rosnode rostopic rosservice rosmsg rostest rosunit message_filters roscpp defusedxml distro docutils \
         pyparsing catkin rosclean; do
  [ -e "$dist/$m" ] || { echo "py38: $dist/$m is missing (a Debian package of tools/debian-packages.txt?)"; exit 1; }
  ln -s "$dist/$m" "$rospy_dir/$m"
done
# The devel space's Python (our packages and the generated messages), the ROS modules, then the import-only stubs.
export PYTHONPATH="$top/devel/lib/python3/dist-packages:$top/$rospy_dir:$top/tests/py38/stubs"
export PYTHONNOUSERSITE=1
stubs=$(cd tests/py38/stubs && ls)
say "stubs for compiled modules: $(echo $stubs)"
say "unit tests and node imports on Python 3.8"
mkdir -p out/test-results
# Tests marked skip_py38_layer exercise no 3.8-specific path (their code runs here through cheaper tests; the
# reasons are in their markers and README.md): run by the 3.11 layer only.
say "not run on 3.8 (marker skip_py38_layer; the 3.11 layer runs them):" \
  "$(grep -rl --include='test_*.py' 'mark.skip_py38_layer' src tests | sort | tr '\n' ' ')"
"$venv/bin/python" -m pytest -m "not integration and not quarantine and not skip_py38_layer" -p no:cacheprovider \
  --junitxml=out/test-results/pytest-py38.xml -q "$@"
rc=$?
say "pytest exit $rc"
exit $rc
