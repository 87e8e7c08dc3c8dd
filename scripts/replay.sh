#!/usr/bin/env bash
# Replay a recorded run into a live graph: scripts/replay.sh RUN_DIR|FILE.mcap [options]
#   --rate F  --topics T1,T2  --clock  --loop          original timing
#   --follow-clock [--role guidance]                    as a lockstep peer of a live plant
#   --drive-controller                                  open-loop regression of a controller
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
rlv_exec rlv_recording replay "$@"
