#!/usr/bin/env bash
# Campaign throughput, graph against the direct engine, in one measurement (see --help).
#   scripts/engine_bench.sh --workers 2
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_experiments engine_bench "$@"
