#!/usr/bin/env bash
# Lockstep speed of the graph against the transport floor (see --help).
#   scripts/bench.sh              full run: table on stdout
#   scripts/bench.sh --json       the same figures as JSON
#   scripts/bench.sh --quick      short runs (smoke test)
#   scripts/bench.sh --levers     also measure the optimisation levers
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_experiments bench "$@"
