# Sourced by every wrapper in scripts/: bootstrap the workspace (pinned .venv,
# colcon build of what changed), then the ROS environment. A failed bootstrap
# or build stops the wrapper with its error and bootstrap's exit code.
#   . "$(dirname "${BASH_SOURCE[0]}")/preamble.sh"
#   rlv_exec PKG EXE "$@"        # the installed entry point, as `ros2 run PKG EXE`
set -euo pipefail
RLV_SCRIPTS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$RLV_SCRIPTS/bootstrap.sh" --quiet || exit $?
# shellcheck disable=SC1091
. "$RLV_SCRIPTS/env.sh"

rlv_exec() {
    local pkg=$1 exe=$2 path
    shift 2
    path=$(python3 -m rlv_common.resolve "$pkg" "$exe") || exit 2
    exec "$path" "$@"
}
