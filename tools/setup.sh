#!/usr/bin/env bash
# One-command setup of the advanrobot workspace on Debian 12 (run as root, non-interactive,
# idempotent). Steps: check the OS, install Debian packages, make .venv on /usr/bin/python3
# with system site packages, install pinned PyPI requirements, the web page's npm packages, build the
# catkin workspace.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"

step() { printf '\n==> [setup %s/6] %s\n' "$1" "$2"; }
die() { printf 'setup: error: %s\n' "$*" >&2; exit 1; }

step 1 "checking the operating system"
if [ -r /etc/os-release ]; then . /etc/os-release; fi
if [ "${ID:-}" != "debian" ] || [ "${VERSION_ID:-}" != "12" ]; then
  die "this setup supports Debian 12 (bookworm) only; found '${PRETTY_NAME:-unknown}'.
  On Ubuntu 20.04 with ROS Noetic use: rosdep install --from-paths src --ignore-src -y && catkin build
  (see README.md, 'Running on a field robot')."
fi
[ -x /usr/bin/python3 ] || die "/usr/bin/python3 is missing: apt-get install python3"

step 2 "installing Debian packages listed in tools/debian-packages.txt"
mapfile -t pkgs < <(grep -vE '^\s*(#|$)' tools/debian-packages.txt)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  [ "$(id -u)" = 0 ] || die "packages missing (${missing[*]}) and not root: run 'sudo make setup'"
  echo "installing ${#missing[@]} packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "all ${#pkgs[@]} packages already installed"
fi

step 3 "making the Python environment .venv (Debian /usr/bin/python3 with system site packages)"
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c 'import sys; sys.exit(0 if sys.base_prefix == "/usr" else 1)'; then
  rm -rf .venv
  /usr/bin/python3 -m venv --system-site-packages .venv
  echo "created .venv"
else
  echo ".venv exists"
fi

step 4 "installing pinned PyPI requirements (requirements.txt)"
req_hash=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ "$(cat .venv/.requirements.sha256 2>/dev/null)" != "$req_hash" ]; then
  .venv/bin/python -m pip install --disable-pip-version-check -q -r requirements.txt
  echo "$req_hash" > .venv/.requirements.sha256
  echo "installed"
else
  echo "requirements up to date"
fi
.venv/bin/python -c 'import rospy, numpy, cv2, rosbags' || die "the environment cannot import rospy/numpy/cv2/rosbags: remove .venv and run 'make setup' again"

step 5 "installing the web interface's npm packages (src/advanrobot_hri/web/package-lock.json)"
web=src/advanrobot_hri/web
if ! command -v npm > /dev/null; then
  [ "$(id -u)" = 0 ] || die "npm is missing and not root: run 'sudo apt-get install nodejs npm' or 'sudo make setup'"
  echo "npm is missing: installing Debian's nodejs and npm"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q
  apt-get install -y -q --no-install-recommends nodejs npm
fi
lock_hash=$(sha256sum "$web/package-lock.json" | cut -d' ' -f1)
if [ "$(cat "$web/node_modules/.lock.sha256" 2>/dev/null)" != "$lock_hash" ]; then
  npm ci --prefix "$web" --no-audit --no-fund --loglevel=error \
    || die "npm ci failed in $web (the npm registry must be reachable); see the messages above"
  echo "$lock_hash" > "$web/node_modules/.lock.sha256"
  echo "installed"
else
  echo "npm packages up to date"
fi
[ -r "$web/node_modules/roslib/build/roslib.min.js" ] || die "roslib.min.js is missing after npm ci in $web"

step 6 "building the catkin workspace (catkin_make; python relays run .venv/bin/python)"
# testing on: each package's add_rostest() makes its run_tests target (`catkin_make run_tests`, README "Tests")
catkin_make -C "$top" -DPYTHON_EXECUTABLE="$top/.venv/bin/python" -DCATKIN_ENABLE_TESTING=ON > build.log 2>&1 \
  || { tail -40 build.log; die "catkin_make failed; the full log is in build.log"; }
echo "built; log in build.log"
echo
echo "setup done: run 'make test' or 'make demo'"
