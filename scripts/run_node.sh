#!/usr/bin/env bash
# Run one node of the graph: scripts/run_node.sh PKG EXE [args...]
# Uses `ros2 run` where ros2cli exists; otherwise resolves the executable the
# same way (ament index: get_package_prefix(PKG)/lib/PKG/EXE).
if [ $# -lt 2 ]; then
    echo "usage: scripts/run_node.sh PKG EXE [args...]   e.g. scripts/run_node.sh rlv_plant plant_node" >&2
    exit 2
fi
. "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
if command -v ros2 >/dev/null 2>&1; then
    exec ros2 run "$@"
fi
rlv_exec "$@"
