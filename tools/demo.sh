#!/usr/bin/env bash
# The main job: `make demo [WORLD=<name>] [ZONES=a,b] [HRI=1] [NAV=real]`. See src/advanrobot_bringup/README.md.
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
exec python -m advanrobot_bringup.demo "${args[@]}" "$@"
