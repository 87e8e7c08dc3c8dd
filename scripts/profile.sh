#!/usr/bin/env bash
# Where each node process's CPU goes: py-spy (native frames) on the four nodes of one run.
#   scripts/profile.sh --duration 20 --out profiles/now
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_experiments profile "$@"
