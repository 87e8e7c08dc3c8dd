#!/usr/bin/env bash
# Bootstrap if needed, lint (ruff, ruff.toml), then run the test suite on one pytest-xdist
# worker per core (at most 4; RLV_TEST_WORKERS=N to choose, 0 for one process):
#   scripts/test.sh [pytest args...]      e.g. scripts/test.sh -m unit (no ROS graph, seconds)
# Tests marked timing (wall-clock sensitive) run one after the other on one worker.
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
ruff check --quiet ros2_ws/src tests examples || { echo 'test.sh: ruff found the problems above' >&2; exit 1; }
cores=$(nproc 2>/dev/null || echo 1)
workers=${RLV_TEST_WORKERS:-$(( cores < 4 ? cores : 4 ))}
exec python3 -m pytest -n "$workers" --dist loadgroup "$@"
