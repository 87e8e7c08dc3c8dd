#!/usr/bin/env bash
# N consecutive short lockstep runs, each with recorded = published on every counted topic.
#   scripts/repeat.sh                 100 runs of 5 s simulated (about 15 min of wall time)
#   scripts/repeat.sh --runs 3 --duration 1
# Prints one line per run and the count; exit 0 when every run passed with one state digest.
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_experiments repeat "$@"
