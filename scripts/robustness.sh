#!/usr/bin/env bash
# Robustness margins of CABFTSMC and ABFTSMC (each in the paper and bench presets) and BOSMC
# against non-ideal sensors and actuators and three disturbances, 5 sensor-noise seeds, each
# run through the whole graph or --engine direct (see --help): writes docs/robustness.md.
#   scripts/robustness.sh --engine direct       # the committed report (about 10 min here)
#   scripts/robustness.sh --laws cabftsmc --out /tmp/robustness.md
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
export MPLBACKEND=Agg
rlv_exec rlv_experiments robustness "$@"
