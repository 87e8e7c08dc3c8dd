#!/usr/bin/env bash
# One long lockstep run that must stay flat: node RSS, recorder queue, step time, file size.
#   scripts/soak.sh                   30 simulated minutes at 100 Hz (about 10 min of wall time)
#   scripts/soak.sh --minutes 1       a short soak
#   scripts/soak.sh --rate 1000       the 1 kHz variant
# Prints the slopes and pass/fail per target; exit 0 when every target is met.
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_experiments soak "$@"
