#!/usr/bin/env bash
# Set up the virtual environment (installing only when pyproject.toml changed) and run the
# whole test suite: first every test that needs no wall clock, on both cores
# (pytest-xdist; a module's tests on one worker, so that its fixtures are built once), then
# the wall-clock tests (marked `wallclock`: real-time processes,
# signals, races) alone, so that no other test shares the cores with them. Extra
# arguments go to both runs (e.g. a test file, or -k NAME).
set -uo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup_venv.sh test || exit $?
status=0
.venv/bin/python -m pytest -n 2 --dist loadscope -m "not wallclock" "$@" || status=$?
.venv/bin/python -m pytest -m wallclock "$@"
wallclock=$?
# Exit 5 is "no test collected": a selection without wall-clock tests (or without others).
[ "$status" -eq 5 ] && status=0
[ "$wallclock" -eq 5 ] && wallclock=0
[ "$status" -ne 0 ] && exit "$status"
exit "$wallclock"
