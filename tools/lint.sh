#!/usr/bin/env bash
# Lint: ruff (configuration in ruff.toml) and catkin_lint on every package. Exit non-zero on any finding.
set -uo pipefail
rc=0
echo "==> ruff check"
ruff check . || rc=1
echo "==> catkin_lint src"
out=$(catkin_lint -W2 --quiet src 2>&1 | grep -v -e 'cannot load rosdep database' -e 'unknown dependencies will be ignored')
if [ -n "$out" ]; then echo "$out"; rc=1; else echo "catkin_lint: no problems"; fi
exit $rc
