"""Guidance command profiles: load, validate, interpolate, and generate (no ROS).

File format (CSV, comment lines start with ``#``): a header row naming the
columns with their unit, then one row per sample::

    time_s,alpha_cmd_deg,beta_cmd_deg,sigma_cmd_deg
    0.00,10.0,0.0,20.0

Angle columns may be given in ``_deg`` or ``_rad``; time must be ``time_s``,
strictly increasing and finite. Between samples the command is interpolated
linearly; before the first and after the last sample it is held.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CHANNELS = ('alpha', 'beta', 'sigma')
# A command beyond this magnitude in rad is almost surely degrees written as radians.
MAX_PLAUSIBLE_COMMAND_RAD = math.radians(90.0)


class ProfileError(ValueError):
    """A guidance file that cannot be used; the message names file and line."""


@dataclass(frozen=True)
class GuidanceProfile:
    time_s: np.ndarray          # (n,), strictly increasing
    command_rad: np.ndarray     # (n, 3): alpha_c, beta_c, sigma_c
    source: str = '<memory>'

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1])

    def command_at(self, time_s: float) -> np.ndarray:
        """Command [alpha_c, beta_c, sigma_c] in rad at ``time_s`` (linear, held at ends)."""
        return np.array([np.interp(time_s, self.time_s, self.command_rad[:, axis])
                         for axis in range(3)])

    def commands_at(self, times_s) -> np.ndarray:
        """``command_at`` of each time, (n, 3): numpy's interp element by element."""
        return np.stack([np.interp(times_s, self.time_s, self.command_rad[:, axis])
                         for axis in range(3)], axis=1)


def resolve_profile_path(name_or_path: str) -> str:
    """A CSV path as given, or the path of a profile shipped in share/rlv_guidance/profiles."""
    if os.sep in name_or_path or name_or_path.endswith('.csv'):
        return name_or_path
    from ament_index_python.packages import (
        PackageNotFoundError,
        get_package_share_directory,
    )
    try:
        directory = os.path.join(get_package_share_directory('rlv_guidance'), 'profiles')
    except PackageNotFoundError:
        raise ProfileError('package rlv_guidance is not installed '
                           '(source scripts/env.sh)') from None
    path = os.path.join(directory, f'{name_or_path}.csv')
    if not os.path.exists(path):
        shipped = sorted(name[:-4] for name in os.listdir(directory) if name.endswith('.csv'))
        raise ProfileError(f'no shipped guidance profile {name_or_path!r} '
                           f'(shipped: {", ".join(shipped)}; or give a CSV path)')
    return path


def _column_scale(name: str, path: str) -> tuple[str, float]:
    for channel in CHANNELS:
        if name == f'{channel}_cmd_deg':
            return channel, math.pi / 180.0
        if name == f'{channel}_cmd_rad':
            return channel, 1.0
    raise ProfileError(f'{path}: unknown column {name!r}; expected time_s and '
                       f'<alpha|beta|sigma>_cmd_<deg|rad>')


def load_profile(path: str | Path) -> GuidanceProfile:
    """Read and validate a guidance CSV; raise ProfileError naming file and line."""
    path = str(path)
    try:
        with open(path, newline='', encoding='utf-8') as handle:
            rows = [(number, row) for number, row in enumerate(csv.reader(handle), start=1)
                    if row and not row[0].lstrip().startswith('#')]
    except FileNotFoundError:
        raise ProfileError(f'{path}: guidance file not found') from None
    except (OSError, UnicodeDecodeError) as error:
        raise ProfileError(f'{path}: cannot read guidance file ({error})') from None
    if not rows:
        raise ProfileError(f'{path}: guidance file is empty')
    header_line, header = rows[0]
    header = [name.strip() for name in header]
    if 'time_s' not in header:
        raise ProfileError(f'{path}:{header_line}: header has no time_s column')
    scales: dict[str, tuple[int, float]] = {}
    for index, name in enumerate(header):
        if name == 'time_s':
            continue
        channel, scale = _column_scale(name, f'{path}:{header_line}')
        if channel in scales:
            raise ProfileError(f'{path}:{header_line}: channel {channel} given twice')
        scales[channel] = (index, scale)
    missing = [channel for channel in CHANNELS if channel not in scales]
    if missing:
        raise ProfileError(f'{path}:{header_line}: missing column(s) for {", ".join(missing)}')
    time_index = header.index('time_s')
    times, commands = [], []
    for line, row in rows[1:]:
        if len(row) != len(header):
            raise ProfileError(f'{path}:{line}: expected {len(header)} values, got {len(row)}')
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            raise ProfileError(f'{path}:{line}: non-numeric value in {row}') from None
        if not all(math.isfinite(value) for value in values):
            raise ProfileError(f'{path}:{line}: non-finite value in {row}')
        time_s = values[time_index]
        if times and time_s <= times[-1]:
            raise ProfileError(f'{path}:{line}: time {time_s} s is not after {times[-1]} s '
                               f'(time must strictly increase)')
        command = [values[scales[channel][0]] * scales[channel][1] for channel in CHANNELS]
        for channel, value in zip(CHANNELS, command):
            if abs(value) > MAX_PLAUSIBLE_COMMAND_RAD:
                raise ProfileError(
                    f'{path}:{line}: {channel} command {math.degrees(value):.1f} deg exceeds '
                    f'90 deg (degrees given in a _rad column?)')
        times.append(time_s)
        commands.append(command)
    if not times:
        raise ProfileError(f'{path}: guidance file has a header but no samples')
    if times[0] != 0.0:
        raise ProfileError(f'{path}: first sample must be at time 0 s, got {times[0]} s')
    return GuidanceProfile(np.array(times), np.array(commands), source=path)


def quintic_blend(time_s: np.ndarray, start_s: float, end_s: float) -> np.ndarray:
    """0 before start, 1 after end, C2-smooth 10u^3 - 15u^4 + 6u^5 in between."""
    u = np.clip((np.asarray(time_s, dtype=float) - start_s) / (end_s - start_s), 0.0, 1.0)
    return u ** 3 * (10.0 - 15.0 * u + 6.0 * u * u)


def transitions_profile(duration_s: float, sample_period_s: float,
                        initial_deg: tuple[float, float, float],
                        transitions: list[tuple[str, float, float, float]]) -> GuidanceProfile:
    """Profile from constant values plus quintic transitions.

    ``transitions`` holds ``(channel, start_s, end_s, target_deg)`` in time order
    per channel.
    """
    steps = int(round(duration_s / sample_period_s))
    time_s = np.arange(steps + 1) * sample_period_s
    command_deg = np.tile(np.asarray(initial_deg, dtype=float), (time_s.size, 1))
    current = dict(zip(CHANNELS, initial_deg))
    for channel, start_s, end_s, target_deg in transitions:
        axis = CHANNELS.index(channel)
        blend = quintic_blend(time_s, start_s, end_s)
        active = time_s >= start_s
        command_deg[active, axis] = (current[channel]
                                     + (target_deg - current[channel]) * blend[active])
        current[channel] = target_deg
    return GuidanceProfile(time_s, np.radians(command_deg), source='generated')


def reference_profile() -> GuidanceProfile:
    """The 20 s reference profile of docs/design.md section 5, "Reference scenario"."""
    return transitions_profile(20.0, 0.01, (10.0, 0.0, 20.0), [
        ('alpha', 12.0, 16.0, 8.0),
        ('sigma', 10.0, 14.0, -20.0),
    ])


def long_reversals_profile() -> GuidanceProfile:
    """A 60 s profile with three bank reversals and two alpha changes."""
    return transitions_profile(60.0, 0.01, (10.0, 0.0, 20.0), [
        ('alpha', 12.0, 16.0, 8.0),
        ('alpha', 40.0, 44.0, 12.0),
        ('sigma', 10.0, 14.0, -20.0),
        ('sigma', 25.0, 29.0, 25.0),
        ('sigma', 45.0, 49.0, -15.0),
    ])


def write_profile(profile: GuidanceProfile, path: str | Path, comment: str = '') -> None:
    """Write ``profile`` in the CSV format this module reads (degrees)."""
    with open(path, 'w', newline='', encoding='utf-8') as handle:
        for line in comment.splitlines():
            handle.write(f'# {line}\n')
        handle.write('time_s,alpha_cmd_deg,beta_cmd_deg,sigma_cmd_deg\n')
        for time_s, command in zip(profile.time_s, np.degrees(profile.command_rad)):
            handle.write(f'{time_s:.3f},{command[0]:.9f},{command[1]:.9f},{command[2]:.9f}\n')


# The shipped profiles (share/rlv_guidance/profiles/*.csv) and their header comments:
# ``python3 -m rlv_guidance.command_profile DIR`` writes them again, byte for byte.
SHIPPED_PROFILES = {
    'reference': (reference_profile,
                  'Reference guidance profile (docs/design.md section 5, "Reference scenario"), '
                  '20 s, sampled every 10 ms.\n'
                  'alpha_c 10 deg -> 8 deg over 12-16 s; beta_c 0; sigma_c 20 deg -> -20 deg '
                  'over 10-14 s.\n'
                  'Transitions are quintic (C2-smooth). Generated by '
                  'rlv_guidance.command_profile.reference_profile().'),
    'long_reversals': (long_reversals_profile,
                       'Long guidance profile, 60 s, three bank reversals, sampled every 10 ms.\n'
                       'Generated by rlv_guidance.command_profile.long_reversals_profile().'),
}


def write_shipped_profiles(directory: str | Path) -> list[Path]:
    """Write every shipped profile's CSV into ``directory``; the paths written."""
    written = []
    for name, (make, comment) in SHIPPED_PROFILES.items():
        path = Path(directory) / f'{name}.csv'
        write_profile(make(), path, comment)
        written.append(path)
    return written


if __name__ == '__main__':
    import sys
    for written_path in write_shipped_profiles(sys.argv[1] if len(sys.argv) > 1 else '.'):
        print(written_path)
