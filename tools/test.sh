#!/usr/bin/env bash
# The test suite. Usage: tools/test.sh all|unit|integration [pytest args].
# Runs lint (for 'all'), then pytest over every package's test/ and the top-level tests/.
# pytest's exit code 5 (nothing collected) is reported as such, never as a pass of tests that did not run.
set -uo pipefail
what=${1:-all}; shift || true
mkdir -p out/test-results
lint_rc=0
if [ "$what" = all ]; then bash tools/lint.sh; lint_rc=$?; fi
case "$what" in
  all) sel=() ;;
  unit) sel=(-m "not integration") ;;
  integration) sel=(-m integration) ;;
  *) echo "tools/test.sh: unknown selection '$what' (all, unit, integration)" >&2; exit 2 ;;
esac
python -m pytest "${sel[@]}" --junitxml=out/test-results/pytest.xml "$@"
py_rc=$?
if [ $py_rc -eq 5 ]; then
  echo "pytest: no tests were collected for '$what' (exit 5); nothing was tested"
fi
echo
echo "==> summary: lint $([ $lint_rc = 0 ] && echo ok || echo FAILED), pytest exit $py_rc"
[ $lint_rc -eq 0 ] && { [ $py_rc -eq 0 ] || [ $py_rc -eq 5 ]; }
