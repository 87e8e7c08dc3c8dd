# Source this file (bash or zsh) to use the RLV SIL workspace:  . scripts/env.sh
# Sets the ROS 2 environment (the venv's PyPI wheels, or /opt/ros/jazzy where it
# exists), the colcon install prefixes, and keeps DDS (sockets and discovery) on loopback.

# ROS and colcon set-up scripts read unset variables: relax nounset while sourcing.
case $- in *u*) _rlv_nounset=1; set +u ;; *) _rlv_nounset=0 ;; esac

if [ -n "${BASH_SOURCE:-}" ]; then _rlv_env_file="${BASH_SOURCE[0]}"; else _rlv_env_file="$0"; fi
RLV_ROOT="$(cd "$(dirname "$_rlv_env_file")/.." && pwd)"
export RLV_ROOT
unset _rlv_env_file

export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export PYTHONUNBUFFERED=1

if [ -f /opt/ros/jazzy/setup.bash ] && [ -n "${BASH_VERSION:-}" ]; then
    # shellcheck disable=SC1091
    . /opt/ros/jazzy/setup.bash
fi
if [ -f "$RLV_ROOT/.venv/bin/activate" ]; then
    # shellcheck disable=SC1091
    VIRTUAL_ENV_DISABLE_PROMPT=1 . "$RLV_ROOT/.venv/bin/activate"
fi
if [ ! -f /opt/ros/jazzy/setup.bash ] && [ -n "${VIRTUAL_ENV:-}" ]; then
    # The PyPI wheels install an ament prefix at the venv root but do not export it.
    case ":${AMENT_PREFIX_PATH:-}:" in
        *":$VIRTUAL_ENV:"*) ;;
        *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
    esac
    # What ros_wheels_bootstrapper would set by re-executing every interpreter.
    _rlv_libs="$VIRTUAL_ENV/lib"
    for _rlv_dir in "$VIRTUAL_ENV"/lib/python3*/site-packages/ros_*.libs; do
        [ -d "$_rlv_dir" ] && _rlv_libs="$_rlv_libs:$_rlv_dir"
    done
    case ":${LD_LIBRARY_PATH:-}:" in
        *":$VIRTUAL_ENV/lib:"*) ;;
        *) export LD_LIBRARY_PATH="$_rlv_libs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" ;;
    esac
    export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1
    unset _rlv_libs _rlv_dir
fi
if [ -f "$RLV_ROOT/ros2_ws/install/setup.sh" ]; then
    # shellcheck disable=SC1091
    COLCON_CURRENT_PREFIX="$RLV_ROOT/ros2_ws/install" . "$RLV_ROOT/ros2_ws/install/setup.sh"
fi
# The wire stays on loopback: the bench's Fast DDS profile binds every socket to 127.0.0.1
# (rlv_common.ros_environment; a profile of the user's own wins, docs/interface.md). Before
# the workspace is built, rmw's own localhost discovery range.
if _rlv_wire=$(python3 -m rlv_common.ros_environment 2>/dev/null); then
    eval "$_rlv_wire"
else
    export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
fi
unset _rlv_wire
[ "$_rlv_nounset" = 1 ] && set -u
unset _rlv_nounset
