#!/usr/bin/env bash
# Robustness margins of CABFTSMC, ABFTSMC and BOSMC on Case 2 against non-ideal sensors and
# actuators, each run through the whole graph (see --help): writes docs/robustness.md.
#   scripts/robustness.sh                       # all three laws (about 10-15 min here)
#   scripts/robustness.sh --laws cabftsmc --out /tmp/robustness.md
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
export MPLBACKEND=Agg
rlv_exec rlv_experiments robustness "$@"
