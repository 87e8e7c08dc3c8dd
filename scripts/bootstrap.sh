#!/usr/bin/env bash
# Idempotent set-up: .venv with the pinned wheels, then colcon build.
# Uses /opt/ros/jazzy instead of the ROS wheels where it exists.
#   scripts/bootstrap.sh            install what changed, build what changed
#   scripts/bootstrap.sh --force    reinstall the requirements and rebuild
#   scripts/bootstrap.sh --quiet    no "ready" line (the wrappers' mode)
# Progress goes to stderr; any failure exits non-zero with its reason.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
force=0 quiet=0
for arg in "$@"; do
    case "$arg" in
        --force) force=1 ;;
        --quiet) quiet=1 ;;
        *) echo "bootstrap: unknown option $arg (use --force, --quiet)" >&2; exit 2 ;;
    esac
done

PYTHON="${PYTHON:-python3}"
if [ -f /opt/ros/jazzy/setup.bash ]; then
    ros_source=system
    requirements=(requirements.txt)
else
    ros_source=wheels
    requirements=(requirements.txt requirements-ros.txt)
fi

if [ ! -x .venv/bin/python ]; then
    echo "bootstrap: creating .venv ($("$PYTHON" --version))" >&2
    if [ "$ros_source" = system ]; then
        "$PYTHON" -m venv --system-site-packages .venv
    else
        "$PYTHON" -m venv .venv
    fi
fi

wanted="$ros_source $(cat "${requirements[@]}" | sha256sum | cut -d' ' -f1)"
stamp=.venv/.rlv-requirements
if [ "$force" = 1 ] || [ "$(cat "$stamp" 2>/dev/null)" != "$wanted" ]; then
    echo "bootstrap: installing pinned requirements (${requirements[*]})" >&2
    .venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip >&2
    args=()
    for file in "${requirements[@]}"; do args+=(-r "$file"); done
    .venv/bin/python -m pip install --quiet --disable-pip-version-check "${args[@]}" >&2
    echo "$wanted" > "$stamp"
fi

# shellcheck disable=SC1091
. scripts/env.sh
build_stamp=ros2_ws/install/.rlv-build-stamp
if [ "$force" = 1 ] || [ ! -f "$build_stamp" ] \
        || [ -n "$(find ros2_ws/src examples -newer "$build_stamp" -print -quit)" ]; then
    echo "bootstrap: colcon build" >&2
    mkdir -p ros2_ws/log
    # The workspace, and the examples (an external controller package: docs/interface.md).
    (cd ros2_ws && colcon --log-base log build --base-paths src ../examples --build-base build \
        --install-base install \
        > log/rlv-build.log 2>&1) || {
        echo "bootstrap: colcon build failed; see ros2_ws/log/rlv-build.log" >&2
        tail -30 ros2_ws/log/rlv-build.log >&2
        exit 1
    }
    touch "$build_stamp"
fi
[ "$quiet" = 1 ] || echo "bootstrap: ready ($ros_source ROS 2 Jazzy, workspace ros2_ws/install)"
