"""Aerodynamic models: table parsing, interpolation, range policy, defaults."""

import math
import warnings

import pytest

from rlv_plant.aerodynamics import (
    DEFAULT_ALPHA_DEG,
    DEFAULT_MACH,
    DRAG_QUADRATIC_PER_RAD2,
    AerodynamicModel,
    AerodynamicRangeWarning,
    AerodynamicTableError,
    AnalyticAerodynamics,
    TableAerodynamics,
    load_default_aerodynamics,
    load_table_aerodynamics,
    write_default_tables,
)

ALPHAS_DEG = (-5.0, 0.0, 10.0, 30.0)
MACHS = (2.0, 6.0, 10.0)
BETAS_DEG = (-5.0, 0.0, 5.0)


def bilinear(alpha_deg, mach):
    return 0.1 + 0.02 * alpha_deg - 0.003 * mach + 0.0007 * alpha_deg * mach


def write_2d(path, function, alphas=ALPHAS_DEG, machs=MACHS):
    lines = ['# test table', 'alpha_deg\\mach,' + ','.join(str(m) for m in machs)]
    lines += [','.join([str(a)] + [repr(function(a, m)) for m in machs]) for a in alphas]
    path.write_text('\n'.join(lines) + '\n')
    return path


def write_1d(path, function=lambda beta: -0.01 * beta):
    lines = ['beta_deg,CY'] + [f'{b},{function(b)!r}' for b in BETAS_DEG]
    path.write_text('\n'.join(lines) + '\n')
    return path


@pytest.fixture
def table_paths(tmp_path):
    return (write_2d(tmp_path / 'cl.csv', bilinear),
            write_2d(tmp_path / 'cd.csv', lambda a, m: 2.0 * bilinear(a, m)),
            write_1d(tmp_path / 'cy.csv'))


def test_bilinear_interpolation_is_exact_on_a_bilinear_function(table_paths):
    model = load_table_aerodynamics(*table_paths)
    for alpha_deg in (-5.0, -2.5, 0.0, 3.3, 17.0, 29.99, 30.0):
        for mach in (2.0, 2.7, 6.0, 9.1, 10.0):
            for beta_deg in (-5.0, -1.2, 0.0, 4.4):
                cl, cd, cy = model.coefficients(math.radians(alpha_deg), math.radians(beta_deg),
                                                mach)
                assert cl == pytest.approx(bilinear(alpha_deg, mach), abs=1e-12)
                assert cd == pytest.approx(2.0 * bilinear(alpha_deg, mach), abs=1e-12)
                assert cy == pytest.approx(-0.01 * beta_deg, abs=1e-12)
    assert model.out_of_range_queries == 0


MALFORMED = {
    'non_numeric_cell': ('alpha_deg\\mach,2,6\n-5,0.1,0.2\n0,0.1,abc\n', 3, 'not a number'),
    'ragged_row': ('alpha_deg\\mach,2,6\n-5,0.1,0.2\n0,0.1\n', 3, 'ragged'),
    'non_increasing_alpha': ('alpha_deg\\mach,2,6\n0,0.1,0.2\n0,0.1,0.2\n', 3,
                             'strictly increasing'),
    'non_increasing_mach': ('# c\nalpha_deg\\mach,6,2\n0,0.1,0.2\n5,0.1,0.2\n', 2,
                            'strictly increasing'),
    'nan_cell': ('alpha_deg\\mach,2,6\n-5,0.1,nan\n0,0.1,0.2\n', 2, 'finite'),
    'inf_breakpoint': ('alpha_deg\\mach,2,inf\n-5,0.1,0.2\n0,0.1,0.2\n', 1, 'finite'),
    'wrong_header': ('alpha,2,6\n-5,0.1,0.2\n0,0.1,0.2\n', 1, 'header'),
    'single_row': ('alpha_deg\\mach,2,6\n\n-5,0.1,0.2\n', None, 'at least two'),
}


@pytest.mark.parametrize('case', sorted(MALFORMED))
def test_malformed_2d_table_names_file_and_line(tmp_path, table_paths, case):
    text, line, message = MALFORMED[case]
    bad = tmp_path / f'{case}.csv'
    bad.write_text(text)
    with pytest.raises(AerodynamicTableError, match=message) as raised:
        load_table_aerodynamics(bad, table_paths[1], table_paths[2])
    expected = f'{bad}:{line}:' if line is not None else f'{bad}:'
    assert str(raised.value).startswith(expected)
    assert isinstance(raised.value, ValueError)


def test_malformed_1d_table_names_file_and_line(tmp_path, table_paths):
    bad = tmp_path / 'cy.csv'
    bad.write_text('beta_deg,CY\n-5,0.05\n0,x\n')
    with pytest.raises(AerodynamicTableError, match=rf'^{bad}:3: CY value'):
        load_table_aerodynamics(table_paths[0], table_paths[1], bad)


def test_missing_and_empty_files(tmp_path, table_paths):
    missing = tmp_path / 'nope.csv'
    with pytest.raises(AerodynamicTableError, match='not found') as raised:
        load_table_aerodynamics(table_paths[0], missing, table_paths[2])
    assert str(missing) in str(raised.value)
    empty = tmp_path / 'empty.csv'
    empty.write_text('# only a comment\n\n')
    with pytest.raises(AerodynamicTableError, match='empty'):
        load_table_aerodynamics(empty, table_paths[1], table_paths[2])


def test_out_of_range_clamps_and_reports_once_per_table_axis_side(table_paths):
    messages = []
    model = load_table_aerodynamics(*table_paths, on_out_of_range=messages.append)
    edge = model.coefficients(math.radians(30.0), 0.0, 10.0)
    for _ in range(3):
        assert model.coefficients(math.radians(45.0), 0.0, 25.0) == pytest.approx(edge)
    # CL and CD each report alpha-above and Mach-above exactly once.
    assert len(messages) == 4
    assert all('clamped' in message for message in messages)
    assert any('CL: alpha = 45 deg is above' in message for message in messages)
    assert model.out_of_range_queries == 12
    model.coefficients(math.radians(-9.0), math.radians(8.0), 0.5)     # new sides and beta
    assert len(messages) == 4 + 5
    low_edge = model.coefficients(math.radians(-5.0), math.radians(5.0), 2.0)
    assert model.coefficients(math.radians(-9.0), math.radians(8.0), 0.5) == pytest.approx(
        low_edge)


def test_out_of_range_without_callback_uses_warnings_once(table_paths):
    model = load_table_aerodynamics(*table_paths)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        for _ in range(5):
            model.coefficients(0.0, 0.0, 30.0)
    assert [w.category for w in caught] == [AerodynamicRangeWarning] * 2     # CL and CD


def test_nan_query_raises(table_paths):
    model = load_table_aerodynamics(*table_paths)
    with pytest.raises(ValueError, match='NaN'):
        model.coefficients(math.nan, 0.0, 5.0)
    with pytest.raises(ValueError, match='NaN'):
        AnalyticAerodynamics().coefficients(0.0, 0.0, math.nan)


def test_shipped_defaults_reproduce_the_fit_to_interpolation_error():
    table, fit = load_default_aerodynamics(), AnalyticAerodynamics()
    step_rad = math.radians(DEFAULT_ALPHA_DEG[1] - DEFAULT_ALPHA_DEG[0])
    # Linear interpolation of a alpha^2 errs by at most a h^2 / 4; the CSV holds
    # 10 significant digits, hence the 1e-10 slack.
    drag_tolerance = DRAG_QUADRATIC_PER_RAD2 * step_rad ** 2 / 4.0 + 1e-10
    worst_drag = 0.0
    for tenth_deg in range(-100, 401, 7):
        alpha = math.radians(tenth_deg / 10.0)
        for mach in (1.0, 3.3, 15.0, 24.9, 25.0):
            beta = math.radians(tenth_deg / 50.0)
            cl, cd, cy = table.coefficients(alpha, beta, mach)
            fit_cl, fit_cd, fit_cy = fit.coefficients(alpha, beta, mach)
            assert cl == pytest.approx(fit_cl, abs=1e-9)
            assert cy == pytest.approx(fit_cy, abs=1e-9)
            assert abs(cd - fit_cd) <= drag_tolerance
            worst_drag = max(worst_drag, abs(cd - fit_cd))
    assert worst_drag > 0.5 * drag_tolerance            # the bound is the real one
    assert table.out_of_range_queries == 0


def test_fit_values_from_the_source():
    cl, cd, cy = AnalyticAerodynamics().coefficients(0.1, 0.02, 15.0)
    assert cl == pytest.approx(0.06203)
    assert cd == pytest.approx(0.6450 * 0.01 + 0.0043378 * 0.1 + 0.003772)
    assert cy == pytest.approx(-0.5 * 0.02)


def test_shipped_tables_are_regenerated_identically(tmp_path):
    from rlv_plant.aerodynamics import DEFAULT_TABLE_DIRECTORY, DEFAULT_TABLE_FILES
    write_default_tables(tmp_path)
    for name in DEFAULT_TABLE_FILES:
        assert (tmp_path / name).read_text() == (DEFAULT_TABLE_DIRECTORY / name).read_text()
        assert 'source' in (DEFAULT_TABLE_DIRECTORY / name).read_text() or name.endswith('CY.csv')
    assert 'ASSUMPTION' in (DEFAULT_TABLE_DIRECTORY / 'default_CY.csv').read_text()
    header = [line for line
              in (DEFAULT_TABLE_DIRECTORY / 'default_CL.csv').read_text().splitlines()
              if not line.startswith('#')][0]
    assert header.split(',')[1:] == [f'{m:g}' for m in DEFAULT_MACH]


def test_moment_coefficients_default_to_zero(table_paths):
    for model in (AnalyticAerodynamics(), load_table_aerodynamics(*table_paths)):
        assert isinstance(model, AerodynamicModel)
        assert model.moment_coefficients(0.3, 0.1, 12.0) == (0.0, 0.0, 0.0)


def test_a_replacement_model_needs_only_coefficients():
    class Constant(AerodynamicModel):
        def coefficients(self, alpha_rad, beta_rad, mach):
            return 0.1, 0.05, 0.0

    assert Constant().coefficients(0.0, 0.0, 5.0) == (0.1, 0.05, 0.0)
    assert Constant().moment_coefficients(0.0, 0.0, 5.0) == (0.0, 0.0, 0.0)
    with pytest.raises(TypeError):
        AerodynamicModel()
    assert TableAerodynamics.__mro__[1] is AerodynamicModel
