#!/usr/bin/env bash
# The main job: `make demo [WORLD=<name>] [ZONES=a,b] [HRI=1]`. See src/advanrobot_bringup/README.md.
set -uo pipefail
args=(--world "${WORLD:-demo_store}")
[ -n "${ZONES:-}" ] && args+=(--zones "$ZONES")
[ "${HRI:-0}" = 1 ] && args+=(--hri)
exec python -m advanrobot_bringup.demo "${args[@]}" "$@"
