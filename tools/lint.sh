#!/usr/bin/env bash
# Lint: ruff (configuration in ruff.toml) and catkin_lint on every package. Exit non-zero on any finding.
set -uo pipefail
rc=0
echo "==> ruff check"
ruff check . || rc=1
echo "==> vermin: every line runs on Python 3.8 (Noetic on Ubuntu 20.04) and later"
# --eval-annotations: pydantic, FastAPI and get_type_hints evaluate them; union-types: `X | Y` at run time (a
# heuristic: `a | b` of ints is marked `# novermin` on its line)
if ! vermin -t=3.8- --eval-annotations --feature union-types --no-tips --violations -q --exclude-regex "(node_modules|/build/|/devel/)" \
    src tools bench tests; then
  echo "vermin: the lines above need a Python newer than 3.8; see 'Python 3.8' in README.md"; rc=1
fi
echo "==> catkin_lint src"
out=$(catkin_lint -W2 --quiet src 2>&1 | grep -v -e 'cannot load rosdep database' -e 'unknown dependencies will be ignored')
if [ -n "$out" ]; then echo "$out"; rc=1; else echo "catkin_lint: no problems"; fi
exit $rc
