#!/usr/bin/env bash
# The test suite. Usage: tools/test.sh all|unit|integration [pytest args].
# Runs lint and the Python 3.8 layer (for 'all'), then pytest over every package's test/ and the top-level tests/, then (for 'all' and
# 'integration') every shipped rostest through tools/rostests.sh.
# pytest's exit code 5 (nothing collected) is reported as such, never as a pass of tests that did not run.
set -uo pipefail
what=${1:-all}; shift || true
mkdir -p out/test-results
# no test may change a tracked file (issue 20): the tracked files that differ from HEAD now, with their hashes,
# compared at the end (tools/tracked_files.py; outside a git checkout it says so and the check is skipped)
tracked_snapshot=out/test-results/tracked-before.json
python tools/tracked_files.py snapshot "$tracked_snapshot"
lint_rc=0
py38_rc=0
if [ "$what" = all ]; then bash tools/lint.sh; lint_rc=$?; fi
# the Python 3.8 layer (ROS Noetic's Python): unit tests and node imports on .venv38; a loud skip without a 3.8
if [ "$what" = all ]; then bash tools/test_py38.sh; py38_rc=$?; fi
# Tests marked `quarantine` are known to be flaky (a bug each, named in its marker's reason): they are listed,
# not run; run them with `python -m pytest -m quarantine`.
case "$what" in
  all) sel=(-m "not quarantine") ;;
  unit) sel=(-m "not integration and not quarantine") ;;
  integration) sel=(-m "integration and not quarantine") ;;
  *) echo "tools/test.sh: unknown selection '$what' (all, unit, integration)" >&2; exit 2 ;;
esac
quarantined=$(python -m pytest -q --collect-only -m quarantine 2>/dev/null | grep -c '::' || true)
[ "$quarantined" -gt 0 ] && echo "quarantined (flaky, not run): $quarantined tests; see 'python -m pytest -m quarantine --co'"
python -m pytest "${sel[@]}" --junitxml=out/test-results/pytest.xml "$@"
py_rc=$?
if [ $py_rc -eq 5 ]; then
  echo "pytest: no tests were collected for '$what' (exit 5); nothing was tested"
fi
# the shipped .test files, through rostest itself (tools/rostests.sh), for 'all' and 'integration';
# ROSTEST_FILTER=<pkg/name part> runs only the matching ones
rostest_rc=0; rostest_line="not run"
if [ "$what" = all ] || [ "$what" = integration ]; then
  echo
  echo "==> rostest (every src/*/test/*.test)"
  bash tools/rostests.sh "${ROSTEST_FILTER:-}" | tee out/test-results/rostest-summary.txt
  rostest_rc=${PIPESTATUS[0]}
  rostest_line=$(grep -E '^rostest: [0-9]+ passed' out/test-results/rostest-summary.txt)
  rostest_line=${rostest_line#rostest: }
  [ $rostest_rc -eq 0 ] || rostest_line="FAILED (${rostest_line:-exit $rostest_rc})"
fi
echo
echo "==> tracked files (none may change while the tests run)"
python tools/tracked_files.py check "$tracked_snapshot" --what "make test ($what)"
tracked_rc=$?
tracked_line=$(case $tracked_rc in 0) echo unchanged ;; 3) echo "not checked (not a git checkout)" ;; 1) echo CHANGED ;; *) echo "CHECK FAILED" ;; esac)
py38_line=$(case $py38_rc in 0) echo ok ;; 3) echo SKIPPED ;; *) echo FAILED ;; esac)
[ "$what" = all ] || py38_line="not run"
echo "==> summary: lint $([ $lint_rc = 0 ] && echo ok || echo FAILED), python 3.8 layer ${py38_line}, pytest exit $py_rc, rostest ${rostest_line}, tracked files ${tracked_line}"
[ $lint_rc -eq 0 ] && { [ $py38_rc -eq 0 ] || [ $py38_rc -eq 3 ]; } && { [ $py_rc -eq 0 ] || [ $py_rc -eq 5 ]; } && [ $rostest_rc -eq 0 ] && { [ $tracked_rc -eq 0 ] || [ $tracked_rc -eq 3 ]; }
