#!/usr/bin/env bash
# Experiments on the control laws, no ROS (see --help); Markdown table on stdout.
#   scripts/law_study.sh oscillation [--rate 1000]   cause of the steady-state oscillation
#   scripts/law_study.sh saturation                  Case 2 with the additions switched off
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_experiments law_study "$@"
