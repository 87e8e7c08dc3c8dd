#!/usr/bin/env bash
# Run a Monte Carlo campaign of SIL runs on Dask (see --help, docs/campaigns.md).
#   scripts/campaign.sh campaigns/envelope.yaml --out campaigns/envelope-run
#   scripts/campaign.sh SPEC --scheduler tcp://127.0.0.1:8786 --out DIR --resume
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_experiments campaign "$@"
