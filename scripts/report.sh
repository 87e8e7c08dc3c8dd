#!/usr/bin/env bash
# Report of a recorded run: RUN_DIR/report.md, RUN_DIR/figures/*.png, metrics in summary.json.
#   scripts/report.sh runs/case2-20250101T000000Z
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
export MPLBACKEND=Agg
rlv_exec rlv_analysis report "$@"
