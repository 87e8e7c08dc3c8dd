#!/usr/bin/env bash
# Bootstrap if needed, lint (ruff, ruff.toml), then the suite in its two tiers:
#   scripts/test.sh                  tests/unit (no rclpy: its guard on), then tests/graph
#   scripts/test.sh -q -x            the same, these pytest options for both
#   scripts/test.sh tests/unit/test_atmosphere.py -k sutton    one pytest session as given
# RLV_TEST_WORKERS=N: pytest-xdist workers per tier (default 2; 0: one process). Tests
# marked timing run one after the other on one worker.
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
ruff check --quiet ros2_ws/src tests examples || { echo 'test.sh: ruff found the problems above' >&2; exit 1; }
workers=(-n "${RLV_TEST_WORKERS:-2}" --dist loadgroup)
for arg in "$@"; do
    case "$arg" in
        tests|tests/*|*.py|*::*) exec python3 -m pytest "${workers[@]}" "$@" ;;
    esac
done
# Both tiers run whatever the first gives; a -k or -m that selects nothing in one tier
# (pytest's exit 5) fails only if it selects nothing in either.
status=0 selected=0
for tier in tests/unit tests/graph; do
    code=0
    python3 -m pytest "${workers[@]}" "$@" "$tier" || code=$?
    case "$code" in
        0) selected=1 ;;
        5) ;;
        *) selected=1; status=$code ;;
    esac
done
[ "$status" -eq 0 ] && [ "$selected" -eq 0 ] && status=5
exit "$status"
