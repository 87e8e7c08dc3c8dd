#!/usr/bin/env bash
# Bootstrap if needed, then run the test suite: scripts/test.sh [pytest args...]
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
exec python3 -m pytest "$@"
