"""The environment every process of the bench that starts ROS gets: the discovery range and
the Fast DDS profile (docs/interface.md, "The wire: loopback only").

By default the bench's profile (``share/rlv_common/dds/loopback_only.xml``) binds every
socket to 127.0.0.1 and discovers on 127.0.0.1 only; it carries the range itself, so the
range is ``SYSTEM_DEFAULT``: under ``LOCALHOST`` rmw_fastrtps (Jazzy) appends a UDPv4
transport of its own without an interface allowlist, whose send sockets bind 0.0.0.0 and
the machine's external address. A user's own profile wins (either variable below, set to
another file): then their ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is kept (``SUBNET`` opens the
graph to a second host on purpose), ``LOCALHOST`` if they set none.

The node runtime applies it before ``rclpy.init`` (so ``ros2 run`` gets it too), the runner
passes it to every child (an external controller included), ``scripts/env.sh`` exports it
(``python3 -m rlv_common.ros_environment`` prints the ``export`` lines). No rclpy here.
"""

from __future__ import annotations

import os
import shlex
import sys

RANGE_VARIABLE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
# Fast DDS 2.x (Jazzy) reads the first, Fast DDS 3 the second; the bench sets both.
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
PROFILE_NAME = os.path.join('dds', 'loopback_only.xml')
# Without the bench's profile (not installed): rmw's own localhost range.
FALLBACK_RANGE = 'LOCALHOST'
RANGE_WITH_PROFILE = 'SYSTEM_DEFAULT'


def bench_profile() -> str | None:
    """The installed loopback-only profile, None when rlv_common is not installed."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        path = os.path.join(get_package_share_directory('rlv_common'), PROFILE_NAME)
    except PackageNotFoundError:
        return None
    return path if os.path.isfile(path) else None


def users_profile(environ, bench: str | None) -> str | None:
    """A profile the user named (not the bench's own), else None."""
    for name in PROFILE_VARIABLES:
        value = environ.get(name, '')
        if value and (bench is None or os.path.realpath(value) != os.path.realpath(bench)):
            return value
    return None


def ros_environment(environ=None) -> dict[str, str | None]:
    """The changes to ``environ`` (default: this process's): a value to set, or None for a
    variable to unset (the bench's profile left in the other variable beside a user's)."""
    environ = os.environ if environ is None else environ
    bench = bench_profile()
    if users_profile(environ, bench) is not None:
        leftovers = {name: None for name in PROFILE_VARIABLES
                     if users_profile({name: environ.get(name, '')}, bench) is None}
        return {RANGE_VARIABLE: environ.get(RANGE_VARIABLE) or FALLBACK_RANGE, **leftovers}
    if bench is None:
        return {RANGE_VARIABLE: FALLBACK_RANGE}
    return {RANGE_VARIABLE: RANGE_WITH_PROFILE, **{name: bench for name in PROFILE_VARIABLES}}


def apply(environ=None):
    """Make the changes in ``environ`` (default: ``os.environ``, before ``rclpy.init``);
    returns ``environ``."""
    environ = os.environ if environ is None else environ
    for name, value in ros_environment(environ).items():
        if value is None:
            environ.pop(name, None)
        else:
            environ[name] = value
    return environ


def main() -> int:
    for name, value in ros_environment().items():
        print(f'unset {name}' if value is None else f'export {name}={shlex.quote(value)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
