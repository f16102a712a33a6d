#!/usr/bin/env bash
# The main job: `make demo [WORLD=<name>] [ZONES=a,b] [HRI=1] [NAV=real]`. See src/advanrobot_bringup/README.md.
# The demo writes only under out/demo: it fails, naming them, when a tracked file changed while it ran (issue 20;
# tools/tracked_files.py, skipped outside a git checkout).
set -uo pipefail
args=(--world "${WORLD:-demo_store}")
[ -n "${ZONES:-}" ] && args+=(--zones "$ZONES")
[ "${HRI:-0}" = 1 ] && args+=(--hri)
if [ -n "${NAV:-}" ]; then
  args+=(--nav "$NAV")
  # NAV=real with the real nodes in a catkin workspace the user sourced before make: tools/run's
  # devel/setup.bash rolled that overlay back, so it is extended again here (the Makefile passes the caller's
  # CMAKE_PREFIX_PATH); on a Noetic machine /opt/ros/noetic is in our own chain already
  if [ "$NAV" = real ] && [ -n "${ADVANROBOT_CALLER_PREFIX_PATH:-}" ]; then
    IFS=: read -r -a caller <<< "$ADVANROBOT_CALLER_PREFIX_PATH"
    for ((i = ${#caller[@]} - 1; i >= 0; i--)); do
      ws=${caller[i]}
      case ":${CMAKE_PREFIX_PATH:-}:" in *":$ws:"*) continue ;; esac
      if [ -f "$ws/.catkin" ] && [ -f "$ws/setup.bash" ]; then
        set +u
        # shellcheck disable=SC1090,SC1091
        source "$ws/setup.bash" --extend
        set -u
      fi
    done
  fi
fi
snapshot=$(mktemp "${TMPDIR:-/tmp}/advanrobot-demo-tracked.XXXXXX")
trap 'rm -f "$snapshot"' EXIT
python tools/tracked_files.py snapshot "$snapshot"
# make bench-demo (--bench-json FILE) writes its committed result on purpose: that one file is allowed
allow=()
prev=""
for a in "$@"; do
  [ "$prev" = --bench-json ] && allow+=(--allow "$a")
  case "$a" in --bench-json=*) allow+=(--allow "${a#--bench-json=}") ;; esac
  prev=$a
done
python -m advanrobot_bringup.demo "${args[@]}" "$@"
rc=$?
python tools/tracked_files.py check "$snapshot" --what "make demo" "${allow[@]}"
tracked_rc=$?
[ $rc -eq 0 ] || exit $rc
[ $tracked_rc -eq 0 ] || [ $tracked_rc -eq 3 ] || exit 1
