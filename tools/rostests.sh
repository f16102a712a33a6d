#!/usr/bin/env bash
# Every shipped rostest (src/*/test/*.test), one after another, through rostest itself, as a user's
# `rostest <pkg> <file>.test` runs them. Usage: tools/rostests.sh [name-filter]   (run it through tools/run).
# rostest starts its own master on a free port (its default: no fixed 11311 or 22422), so a roscore or another
# run elsewhere does not clash. JUnit XML: out/test-results/rostest/<pkg>/rostest-test_<name>.xml; each run's
# output in out/test-results/rostest/logs/. Prints one line per test file and a summary; exits 1 on any failure.
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
filter=${1:-}
results=$top/out/test-results/rostest
logs=$results/logs
rm -rf "$results"
mkdir -p "$logs" "$top/out/tmp"
# a private ROS_HOME and log folder: the runs' logs stay out of ~/.ros; loopback only
ros_home=$(mktemp -d "$top/out/tmp/rostest-home.XXXXXX")
trap 'rm -rf "$ros_home"' EXIT
export ROS_HOME=$ros_home ROS_HOSTNAME=localhost
unset ROS_IP ROS_MASTER_URI
per_test_s=${ROSTEST_TIMEOUT_S:-300}

mapfile -t files < <(find src -path '*/test/*.test' -not -path '*/node_modules/*' | sort)
passed=0; failed=0; failed_names=()
start_all=$SECONDS
for file in "${files[@]}"; do
  pkg=$(echo "$file" | cut -d/ -f2)
  name=$(basename "$file" .test)
  [ -n "$filter" ] && [[ "$pkg/$name" != *"$filter"* ]] && continue
  log=$logs/${pkg}_${name}.log
  export ROS_LOG_DIR=$ros_home/log/${pkg}_${name}
  t0=$SECONDS
  timeout --signal=INT --kill-after=30 "$per_test_s" rostest --results-base-dir "$results" "$pkg" "$name.test" \
    > "$log" 2>&1
  rc=$?
  took=$((SECONDS - t0))
  # roslaunch's teardown escalates to SIGKILL for a node that ignores SIGINT: say so (issue 16, clean shutdown)
  killed=$(grep -rhoE '\[[^]]+\] escalating to SIGKILL|process\[[^]]+\]: required SIGKILL' "$log" "$ROS_LOG_DIR" \
    2>/dev/null | sort -u | tr '\n' ' ')
  if [ $rc -eq 0 ]; then
    passed=$((passed + 1)); printf 'rostest %-40s ok (%d s)\n' "$pkg/$name.test" "$took"
  else
    failed=$((failed + 1)); failed_names+=("$pkg/$name.test")
    [ $rc -eq 124 ] && why="timed out after ${per_test_s} s" || why="exit $rc"
    printf 'rostest %-40s FAILED, %s (%d s); the last lines of %s:\n' "$pkg/$name.test" "$why" "$took" "${log#"$top"/}"
    tail -40 "$log" | sed 's/^/    /'
    # the nodes' own logs live in the private ROS_HOME, removed at exit: keep them, and show their warnings
    cp -r "$ROS_LOG_DIR" "$logs/${pkg}_${name}.nodes" 2>/dev/null
    echo "    the nodes' warnings and errors (all logs in ${logs#"$top"/}/${pkg}_${name}.nodes/):"
    grep -rhE '\[(WARN|WARNING|ERROR|FATAL)\]' "$ROS_LOG_DIR" 2>/dev/null | sort -u | tail -25 | cut -c1-300 | sed 's/^/    /'
  fi
  [ -n "$killed" ] && echo "    teardown: $killed"
done
echo "rostest files run in $((SECONDS - start_all)) s; JUnit XML in ${results#"$top"/}/"
echo "rostest: $passed passed, $failed failed"
[ $failed -eq 0 ] || { echo "rostest: failed: ${failed_names[*]}"; exit 1; }
[ $passed -gt 0 ] || { echo "rostest: no .test file matched '${filter}'"; exit 1; }
