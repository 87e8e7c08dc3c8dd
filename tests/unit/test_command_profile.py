"""Guidance profile files: validation errors name file and line; values are right."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest

from rlv_guidance.command_profile import (
    ProfileError,
    load_profile,
    quintic_blend,
    reference_profile,
    resolve_profile_path,
)

HEADER = 'time_s,alpha_cmd_deg,beta_cmd_deg,sigma_cmd_deg\n'


def write(tmp_path, text, name='profile.csv'):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_shipped_reference_profile_matches_design():
    profile = load_profile(resolve_profile_path('reference'))
    assert profile.duration_s == 20.0
    deg = lambda t: np.degrees(profile.command_at(t))  # noqa: E731
    np.testing.assert_allclose(deg(5.0), [10.0, 0.0, 20.0], atol=1e-9)
    np.testing.assert_allclose(deg(12.0), [10.0, 0.0, 0.0], atol=1e-9)   # reversal midpoint
    np.testing.assert_allclose(deg(19.0), [8.0, 0.0, -20.0], atol=1e-9)
    np.testing.assert_allclose(deg(14.0)[0], 9.0, atol=1e-9)            # alpha midpoint
    generated = reference_profile()
    np.testing.assert_allclose(profile.command_rad, generated.command_rad, atol=1e-10)


def test_quintic_blend_is_c2_smooth_at_the_ends():
    t = np.linspace(0.0, 1.0, 100001)
    blend = quintic_blend(t, 0.0, 1.0)
    first = np.gradient(blend, t)
    second = np.gradient(first, t)
    assert blend[0] == 0.0 and blend[-1] == 1.0
    assert abs(first[0]) < 1e-4 and abs(first[-1]) < 1e-4
    assert abs(second[1]) < 1e-2 and abs(second[-2]) < 1e-2
    assert math.isclose(first.max(), 1.875, rel_tol=1e-3)


def test_linear_interpolation_between_samples_and_hold_at_the_end(tmp_path):
    path = write(tmp_path, HEADER + '0,0,0,0\n1,10,0,-10\n')
    profile = load_profile(path)
    np.testing.assert_allclose(np.degrees(profile.command_at(0.5)), [5.0, 0.0, -5.0])
    np.testing.assert_allclose(np.degrees(profile.command_at(7.0)), [10.0, 0.0, -10.0])


def test_radian_columns_are_accepted(tmp_path):
    path = write(tmp_path, 'time_s,alpha_cmd_rad,beta_cmd_rad,sigma_cmd_rad\n0,0.1,0,0.2\n')
    np.testing.assert_allclose(load_profile(path).command_at(0.0), [0.1, 0.0, 0.2])


@pytest.mark.parametrize('text,message', [
    ('', 'is empty'),
    ('# only a comment\n', 'is empty'),
    (HEADER, 'no samples'),
    ('time_s,alpha_cmd_deg,beta_cmd_deg\n0,1,2\n', 'missing column(s) for sigma'),
    ('t,alpha_cmd_deg,beta_cmd_deg,sigma_cmd_deg\n0,1,2,3\n', 'no time_s column'),
    (HEADER + '0,1,2,3\n1,abc,2,3\n', ':3: non-numeric'),
    (HEADER + '0,1,2,3\n1,nan,2,3\n', ':3: non-finite'),
    (HEADER + '0,1,2,3\n0,1,2,3\n', ':3: time 0.0 s is not after'),
    (HEADER + '0,1,2,3\n2,1,2,3\n1,1,2,3\n', ':4: time 1.0 s is not after 2.0'),
    (HEADER + '0,1,2\n', ':2: expected 4 values, got 3'),
    (HEADER + '1,1,2,3\n', 'first sample must be at time 0'),
    ('time_s,alpha_cmd_rad,beta_cmd_rad,sigma_cmd_rad\n0,10,0,20\n', 'degrees given in a _rad'),
    ('time_s,alpha_cmd_deg,beta_cmd_deg,sigma_cmd_deg,speed\n0,1,2,3,4\n',
     "unknown column 'speed'"),
])
def test_malformed_profiles_fail_with_file_and_line(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ProfileError) as caught:
        load_profile(path)
    assert message in str(caught.value)
    assert str(caught.value).startswith(path)


def test_missing_file_and_unknown_shipped_name():
    with pytest.raises(ProfileError, match='not found'):
        load_profile('/no/such/profile.csv')
    with pytest.raises(ProfileError, match="no shipped guidance profile 'nope'.*reference"):
        resolve_profile_path('nope')


def test_the_shipped_profiles_are_what_their_generators_write(tmp_path):
    from rlv_guidance.command_profile import SHIPPED_PROFILES, write_shipped_profiles
    written = write_shipped_profiles(tmp_path)
    assert [path.stem for path in written] == list(SHIPPED_PROFILES)
    for path in written:
        assert path.read_bytes() == pathlib.Path(resolve_profile_path(path.stem)).read_bytes()
