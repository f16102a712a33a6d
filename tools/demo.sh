#!/usr/bin/env bash
# The main job: `make demo [WORLD=<name>] [ZONES=a,b] [HRI=1]`. See src/advanrobot_bringup/README.md.
# The demo writes only under out/demo: it fails, naming them, when a tracked file changed while it ran (issue 20;
# tools/tracked_files.py, skipped outside a git checkout).
set -uo pipefail
args=(--world "${WORLD:-demo_store}")
[ -n "${ZONES:-}" ] && args+=(--zones "$ZONES")
[ "${HRI:-0}" = 1 ] && args+=(--hri)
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
