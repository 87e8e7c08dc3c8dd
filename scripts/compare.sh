#!/usr/bin/env bash
# Overlay recorded runs: one figure (attitude error, torque per axis) and one metrics table.
#   scripts/compare.sh runs/case1-... runs/case1_bosmc-... [--out DIR] [--label TEXT ...]
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
export MPLBACKEND=Agg
rlv_exec rlv_analysis compare "$@"
