#!/usr/bin/env bash
# Bootstrap if needed, lint (ruff, ruff.toml), then run the test suite:
#   scripts/test.sh [pytest args...]      e.g. scripts/test.sh -m unit (no ROS graph, seconds)
# RLV_TEST_WORKERS=N: N pytest-xdist workers (default 0: one process, what CI runs). Tests
# marked timing run one after the other on one worker; see README "Tests" for what load
# from the other workers can still do to wall-clock checks.
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
ruff check --quiet ros2_ws/src tests examples || { echo 'test.sh: ruff found the problems above' >&2; exit 1; }
exec python3 -m pytest -n "${RLV_TEST_WORKERS:-0}" --dist loadgroup "$@"
