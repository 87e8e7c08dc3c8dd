#!/usr/bin/env bash
# Stability margins of the controller in the seat, measured through the loop: loop-break
# excitation at the plant input, the broken-loop response, gain / phase / delay / disk
# margins against a requirement (see --help, docs/margins.md). Exit 0: it holds on every
# axis; 1: not (one line naming the worst axis and margin); 2: bad usage.
#   scripts/margins.sh --controller cabftsmc --out /tmp/margins-cab
#   scripts/margins.sh --controller-command 'ros2 run my_pkg my_node' --amplitude 1e4
#   scripts/margins.sh --document          # regenerate docs/margins.md (direct engine)
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
cd "$RLV_ROOT"
export MPLBACKEND=Agg
if [ "${1:-}" = --document ]; then
    shift
    rlv_exec rlv_experiments margins_document "$@"
fi
rlv_exec rlv_experiments margins "$@"
