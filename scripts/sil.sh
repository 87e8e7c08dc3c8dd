#!/usr/bin/env bash
# Run one SIL scenario through the whole node graph (see --help).
#   scripts/sil.sh                      # Case 2: CABFTSMC, 3e5 N m limit, 20 s
#   scripts/sil.sh --controller abftsmc --torque-limit none
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_sil sil "$@"
