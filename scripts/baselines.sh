#!/usr/bin/env bash
# CABFTSMC against the industry baselines (ndi_pi, indi) and its own ablations, in the direct
# engine, plus a paired envelope campaign per baseline (see --help): writes docs/baselines.md,
# docs/baselines/results.json and docs/baselines/figures/.
#   scripts/baselines.sh                    # everything (the campaigns: 3 x 500 direct runs)
#   scripts/baselines.sh --stage matrix     # the matrix only (then --stage campaigns)
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
export MPLBACKEND=Agg
rlv_exec rlv_experiments baselines --root "$RLV_ROOT" "$@"
