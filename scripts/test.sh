#!/usr/bin/env bash
# Bootstrap if needed, lint (ruff, ruff.toml), then run the test suite:
#   scripts/test.sh [pytest args...]      e.g. scripts/test.sh -m unit (no ROS graph, seconds)
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
ruff check --quiet ros2_ws/src tests examples || { echo 'test.sh: ruff found the problems above' >&2; exit 1; }
exec python3 -m pytest "$@"
