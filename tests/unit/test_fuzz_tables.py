"""Fuzzing the tables a user gives the bench (docs/reliability.md, "Bad input files: specs,
scenarios, profiles, tables, messages"): guidance CSVs (``sil.sh --guidance``, a scenario's
``guidance``), aerodynamic tables (``plant.aero_table_dir``) and golden-tolerance files
(``compare.sh --tolerances``). Each case is given to the parser the command calls; it must
succeed or raise that parser's one-line error, write nothing, leave the input unchanged -
and what it accepts must be usable: a profile's commands and a table's coefficients finite
wherever they are asked for."""

from __future__ import annotations

import glob
import math
import os

import numpy as np
import yaml
from fuzz_inputs import (
    SCALARS,
    VALUES,
    case_directory,
    mutated,
    nothing_written_but,
    only_refused_with_one_line,
)
from fuzzing import fuzz_settings
from helpers import REPO_ROOT
from hypothesis import given
from hypothesis import strategies as st

from rlv_analysis import golden
from rlv_common.params import ConfigurationError
from rlv_guidance.command_profile import ProfileError, load_profile
from rlv_plant.aerodynamics import (
    DEFAULT_TABLE_FILES,
    AerodynamicTableError,
    load_default_aerodynamics,
)

SRC = os.path.join(REPO_ROOT, 'ros2_ws', 'src')
PROFILES = {path: open(path, 'rb').read() for path in sorted(glob.glob(
    os.path.join(SRC, 'rlv_guidance', 'profiles', '*.csv')))}
AERO_DIR = os.path.join(SRC, 'rlv_plant', 'aero')
AERO = {name: open(os.path.join(AERO_DIR, name), 'rb').read() for name in DEFAULT_TABLE_FILES}
COLUMNS = ['time_s', 'alpha_cmd_deg', 'beta_cmd_deg', 'sigma_cmd_deg', 'alpha_cmd_rad',
           'beta_cmd_rad', 'sigma_cmd_rad']


def write(directory, name: str, content: bytes) -> str:
    path = os.path.join(directory, name)
    with open(path, 'wb') as handle:
        handle.write(content)
    return path


# ------------------------------------------------------------------ guidance CSVs
def profile_case(content: bytes, queries) -> None:
    with case_directory() as directory:
        path = write(directory, 'profile.csv', content)
        with nothing_written_but(directory), only_refused_with_one_line(ProfileError):
            profile = load_profile(path)
            for time_s in queries:
                assert all(math.isfinite(value) for value in profile.command_at(time_s))


cells = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                  st.integers(-10 ** 30, 10 ** 30).map(str), st.text(max_size=6),
                  st.sampled_from(['', 'nan', 'inf', '-inf', '1e999', '1e-999', '0x1', ' 1 ',
                                   '"1"', '1,5', '١']))
rows = st.lists(st.lists(cells, min_size=1, max_size=5), max_size=6)
headers = st.lists(st.sampled_from(COLUMNS) | st.text(max_size=8), min_size=0, max_size=5)
query_times = st.lists(st.floats(-1e3, 1e6) | st.sampled_from([0.0, 1e308, -1e308]),
                       min_size=1, max_size=4)


@fuzz_settings('guidance_csv')
@given(header=headers, body=rows, comment=st.booleans(), queries=query_times)
def test_a_wrong_guidance_csv_is_one_line(header, body, comment, queries):
    lines = (['# a comment'] if comment else []) + [','.join(header)] + [
        ','.join(row) for row in body]
    profile_case('\n'.join(lines).encode('utf-8', 'surrogatepass'), queries)


@fuzz_settings('guidance_csv')
@given(data=st.data(), queries=query_times)
def test_a_mutated_shipped_guidance_csv_is_one_line(data, queries):
    original = PROFILES[data.draw(st.sampled_from(sorted(PROFILES)))]
    # The head of a shipped profile: its header and first samples (the edits land there).
    head = b'\n'.join(original.split(b'\n')[:data.draw(st.integers(4, 40))])
    profile_case(data.draw(mutated(head)), queries)


# ------------------------------------------------------------------ aerodynamic tables
def aero_case(tables: dict[str, bytes], queries) -> None:
    with case_directory() as directory:
        for name, content in tables.items():
            write(directory, name, content)
        with nothing_written_but(directory), only_refused_with_one_line(AerodynamicTableError):
            model = load_default_aerodynamics(directory, on_out_of_range=lambda message: None)
            for alpha_rad, beta_rad, mach in queries:
                coefficients = model.coefficients(alpha_rad, beta_rad, mach)
                assert all(math.isfinite(value) for value in coefficients), coefficients


aero_queries = st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(0, 50)),
                        min_size=1, max_size=4)
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10 ** 20,
                                                                                10 ** 20),
                    st.sampled_from([1e308, -1e308, 1.7e308, 5e-324, 0.0]))


@fuzz_settings('aero_tables')
@given(data=st.data(), queries=aero_queries)
def test_a_mutated_shipped_aero_table_is_one_line(data, queries):
    name = data.draw(st.sampled_from(DEFAULT_TABLE_FILES))
    aero_case({**AERO, name: data.draw(mutated(AERO[name]))}, queries)


@fuzz_settings('aero_tables')
@given(data=st.data(), queries=aero_queries)
def test_an_aero_table_of_wrong_numbers_is_one_line(data, queries):
    """The shipped layout with some cells replaced by wrong numbers (NaN, inf, huge)."""
    name = data.draw(st.sampled_from(DEFAULT_TABLE_FILES))
    lines = AERO[name].decode('utf-8').split('\n')
    data_lines = [index for index, line in enumerate(lines)
                  if line.strip() and not line.lstrip().startswith('#')]
    for _ in range(data.draw(st.integers(1, 4))):
        index = data.draw(st.sampled_from(data_lines))
        cells_of_line = lines[index].split(',')
        cell = data.draw(st.integers(0, len(cells_of_line) - 1))
        cells_of_line[cell] = repr(float(data.draw(numbers)))
        lines[index] = ','.join(cells_of_line)
    aero_case({**AERO, name: '\n'.join(lines).encode('utf-8')}, queries)


# ------------------------------------------------------------------ golden tolerances
def tolerance_case(content: bytes) -> None:
    with case_directory() as directory:
        path = write(directory, 'tolerances.yaml', content)
        with nothing_written_but(directory), only_refused_with_one_line(ConfigurationError):
            tolerances = golden.load_tolerances(path)
            assert set(tolerances) == set(golden.DEFAULTS)
            for settings in tolerances.values():
                assert all(np.isfinite(value) and value >= 0 for value in settings.values())


tolerance_documents = VALUES | st.dictionaries(
    st.sampled_from(sorted(golden.DEFAULTS)) | st.text(max_size=8),
    st.dictionaries(st.sampled_from(['abs', 'rel']) | st.text(max_size=4), SCALARS,
                    max_size=3) | VALUES, max_size=4)


@fuzz_settings('golden_tolerances')
@given(document=tolerance_documents)
def test_a_wrong_tolerance_file_is_one_line(document):
    tolerance_case(yaml.safe_dump(document, allow_unicode=True).encode('utf-8'))


@fuzz_settings('golden_tolerances')
@given(data=st.data())
def test_a_mutated_tolerance_file_is_one_line(data):
    valid = yaml.safe_dump({signal: dict(values) for signal, values in golden.DEFAULTS.items()})
    tolerance_case(data.draw(mutated(valid.encode('utf-8'))))


# ------------------------------------------------------------------ what the fuzzing found
def test_a_table_whose_interpolation_would_overflow_is_refused():
    """Found by the fuzzing: finite but huge neighbours (-1.7e308, 1.7e308) were accepted
    and interpolated to an infinite coefficient; the plant then ended its run."""
    cy = AERO['default_CY.csv'].decode('utf-8').replace('\n-1,0.00872664626\n',
                                                        '\n-1,-1.7e308\n')
    with case_directory() as directory:
        for name, content in {**AERO, 'default_CY.csv': cy.encode('utf-8')}.items():
            write(directory, name, content)
        try:
            load_default_aerodynamics(directory)
        except AerodynamicTableError as error:
            assert 'beyond' in str(error) and 'default_CY.csv' in str(error)
        else:
            raise AssertionError('a coefficient of -1.7e308 was accepted')


def test_a_table_that_is_not_utf8_is_one_line():
    """Found by the fuzzing: a byte that is not UTF-8 raised UnicodeDecodeError."""
    with case_directory() as directory:
        for name, content in {**AERO, 'default_CL.csv': b'\xfd' + AERO['default_CL.csv']}.items():
            write(directory, name, content)
        with only_refused_with_one_line(AerodynamicTableError):
            load_default_aerodynamics(directory)
            raise AssertionError('a table that is not UTF-8 was accepted')
