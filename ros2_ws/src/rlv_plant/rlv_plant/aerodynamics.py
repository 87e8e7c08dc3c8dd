"""Replaceable aerodynamic coefficient models (pure math/numpy, no ROS).

Conventions: angles in rad at the API (alpha angle of attack, beta sideslip),
Mach dimensionless; coefficients are referred to the vehicle's reference
area S (3603 ft^2 for the reference vehicle, see
``rlv_common.reference_vehicle``). Forces are L = q S CL, D = q S CD, Y = q S CY.
Every model implements ``coefficients(alpha_rad, beta_rad, mach) -> (CL, CD,
CY)``; ``moment_coefficients(alpha_rad, beta_rad, mach) -> (Cl, Cm, Cn)``
returns zeros unless a model overrides it, because the controller under test
commands the total body torque (aerodynamic moments are OFF by default in
the plant).

Default coefficients (``AnalyticAerodynamics``) and their source
----------------------------------------------------------------
Curve fits for the NASA Langley winged-cone generic hypersonic vehicle
(Shaughnessy et al., NASA TM-102610, 1990) as published by Wang & Stengel,
"Robust nonlinear control of a hypersonic aircraft", J. Guidance, Control,
and Dynamics 23(4), 2000, and reused by Xu, Mirmirani & Ioannou, "Adaptive
sliding mode control design for a hypersonic flight vehicle", JGCD 27(5),
2004 (reference area 3603 ft^2), alpha in rad::

    CL = 0.6203 alpha
    CD = 0.6450 alpha^2 + 0.0043378 alpha + 0.003772

The fits were made about the Mach 15, 110 000 ft cruise condition and carry
NO Mach dependence; we do not invent one, so the shipped tables are uniform
in Mach and are an extrapolation away from Mach 15 (and at large alpha).
CY(beta) = CY_beta beta with CY_beta = -0.5 /rad is OUR ASSUMPTION: the cited
fits are longitudinal only and we found no published side-force derivative
for this vehicle. The value is of the order of the lift-curve slope, as for
a near-axisymmetric body; replace it when a source is available (only the
side-force table changes).

Table format (``TableAerodynamics``)
------------------------------------
Plain CSV, UTF-8. Lines whose first non-blank character is ``#`` are
comments (put the source there) and blank lines are skipped; line numbers in
error messages count every physical line from 1. 2-D tables (CL, CD)::

    # comment lines...
    alpha_deg\\mach,1,2,3,...,25          <- header: Mach breakpoints
    -10,<CL at alpha=-10 deg, M=1>,...    <- one row per alpha breakpoint (deg)

1-D side-force table::

    beta_deg,CY
    -10,<CY at beta=-10 deg>

Breakpoints must be finite and strictly increasing, with at least two per
axis (angles within +-180 deg, Mach within +-100); every cell numeric, finite and
within +-1e3; every row as long as the header. A
violation raises ``AerodynamicTableError`` (a ValueError) naming the file
and line. Interpolation is bilinear in (alpha_deg, Mach) and linear in
beta_deg, i.e. exact for functions bilinear in the breakpoints.

Angle of attack outside the tables: a VALIDITY LIMIT. ``alpha_range_deg`` is the range
CL and CD both cover; a run whose alpha leaves it is stopped by the plant with one line
(like the sideslip and flight-path limits, ``rlv_plant.plant_model``): the vehicle is then
flying where the bench has no aerodynamic data. Within a step RK4's intermediate
evaluations may still touch the edge and are clamped as below.

Other out-of-range queries (Mach, sideslip; alpha inside an RK4 step): CLAMP AND WARN
ONCE. A query outside a table's breakpoints is evaluated at the nearest edge (no
extrapolation of fits that are already extrapolated); the first excursion per table, axis and side
is reported once through ``on_out_of_range(message)`` if given (the ROS node
passes its logger), else via ``warnings.warn`` with
``AerodynamicRangeWarning``. ``out_of_range_queries`` counts every clamped
query, so a run record can show how often it happened. Rationale: reentry
transients (Mach < 1 at the end, brief alpha excursions) should not abort a
SIL run, but must be visible. NaN inputs raise ValueError.
"""

from __future__ import annotations

import bisect
import math
import warnings
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Callable, Sequence

from rlv_common import reference_vehicle

LIFT_SLOPE_PER_RAD = 0.6203
DRAG_QUADRATIC_PER_RAD2 = 0.6450
DRAG_LINEAR_PER_RAD = 0.0043378
DRAG_ZERO_LIFT = 0.003772
SIDE_FORCE_SLOPE_PER_RAD = -0.5            # ASSUMPTION, see module docstring
REFERENCE_AREA_M2 = reference_vehicle.REFERENCE_AREA_M2   # 3603 ft^2, winged-cone reference area

def _default_table_directory() -> Path:
    """share/rlv_plant/aero of the installed package, else the source tree's aero/."""
    source_tree = Path(__file__).resolve().parent.parent / 'aero'
    if source_tree.is_dir():
        return source_tree
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('rlv_plant')) / 'aero'
    except (ImportError, LookupError):
        return source_tree


DEFAULT_TABLE_DIRECTORY = _default_table_directory()
DEFAULT_TABLE_FILES = ('default_CL.csv', 'default_CD.csv', 'default_CY.csv')
# Grid of the shipped tables.
DEFAULT_ALPHA_DEG = tuple(float(a) for a in range(-10, 41))        # 1 deg steps
DEFAULT_MACH = tuple(float(m) for m in range(1, 26))
DEFAULT_BETA_DEG = tuple(float(b) for b in range(-10, 11))

_TWO_D_HEADER = 'alpha_deg\\mach'
_ONE_D_HEADER = ('beta_deg', 'CY')


# What a table may hold: angles of a half turn, Mach of any reentry, coefficients far above
# any vehicle's (the winged cone's stay below 2).
MAX_ANGLE_DEG = 180.0
MAX_MACH = 100.0
MAX_ABS_COEFFICIENT = 1.0e3


class AerodynamicTableError(ValueError):
    """A coefficient table file is missing or malformed."""


class AerodynamicRangeWarning(UserWarning):
    """A coefficient query left a table's range and was clamped."""


class AerodynamicModel(ABC):
    """Base class: force coefficients, and moment coefficients that default to zero."""

    # The angles of attack the data covers, (low, high) in deg; None: no stated range. The
    # plant stops a run that leaves it (rlv_plant.plant_model.PlantModel.check_state).
    alpha_range_deg: tuple[float, float] | None = None

    @abstractmethod
    def coefficients(self, alpha_rad: float, beta_rad: float,
                     mach: float) -> tuple[float, float, float]:
        """(CL, CD, CY), dimensionless, referred to the reference area."""

    def moment_coefficients(self, alpha_rad: float, beta_rad: float,
                            mach: float) -> tuple[float, float, float]:
        """(Cl, Cm, Cn) roll, pitch, yaw; zero: the control input is the total torque."""
        return 0.0, 0.0, 0.0


def _require_finite_inputs(alpha_rad: float, beta_rad: float, mach: float) -> None:
    if math.isnan(alpha_rad) or math.isnan(beta_rad) or math.isnan(mach):
        raise ValueError(f'aerodynamic query with NaN: alpha={alpha_rad} rad, '
                         f'beta={beta_rad} rad, mach={mach}')


class AnalyticAerodynamics(AerodynamicModel):
    """The winged-cone curve fits of the module docstring, no Mach dependence."""

    def __init__(self, side_force_slope_per_rad: float = SIDE_FORCE_SLOPE_PER_RAD):
        self.side_force_slope_per_rad = float(side_force_slope_per_rad)

    def coefficients(self, alpha_rad, beta_rad, mach):
        _require_finite_inputs(alpha_rad, beta_rad, mach)
        lift = LIFT_SLOPE_PER_RAD * alpha_rad
        drag = (DRAG_QUADRATIC_PER_RAD2 * alpha_rad + DRAG_LINEAR_PER_RAD) * alpha_rad \
            + DRAG_ZERO_LIFT
        return lift, drag, self.side_force_slope_per_rad * beta_rad


class ScaledAerodynamics(AerodynamicModel):
    """Another model's CL, CD, CY each times a scale factor (a campaign's dispersion)."""

    def __init__(self, model: AerodynamicModel, lift_scale: float = 1.0,
                 drag_scale: float = 1.0, side_force_scale: float = 1.0):
        self.model = model
        self.scales = (float(lift_scale), float(drag_scale), float(side_force_scale))
        self.alpha_range_deg = model.alpha_range_deg

    def coefficients(self, alpha_rad, beta_rad, mach):
        lift, drag, side = self.model.coefficients(alpha_rad, beta_rad, mach)
        return lift * self.scales[0], drag * self.scales[1], side * self.scales[2]

    def moment_coefficients(self, alpha_rad, beta_rad, mach):
        return self.model.moment_coefficients(alpha_rad, beta_rad, mach)


# ----------------------------------------------------------------- tables
class _Table1D:
    def __init__(self, name: str, breakpoints: Sequence[float], values: Sequence[float]):
        self.name = name
        self.breakpoints = list(breakpoints)
        self.values = list(values)


class _Table2D:
    def __init__(self, name: str, row_breakpoints: Sequence[float],
                 column_breakpoints: Sequence[float], values: Sequence[Sequence[float]]):
        self.name = name
        self.row_breakpoints = list(row_breakpoints)
        self.column_breakpoints = list(column_breakpoints)
        self.values = [list(row) for row in values]


def _content_lines(path: Path) -> list[tuple[int, str]]:
    """(line number, stripped text) of the non-comment, non-blank lines."""
    try:
        text = path.read_text(encoding='utf-8')
    except FileNotFoundError:
        raise AerodynamicTableError(f'{path}: aerodynamic table file not found') from None
    except OSError as error:
        raise AerodynamicTableError(f'{path}: cannot read aerodynamic table: {error}') from None
    except UnicodeDecodeError as error:
        raise AerodynamicTableError(f'{path}: not UTF-8 text (byte {error.start})') from None
    lines = []
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if stripped and not stripped.startswith('#'):
            lines.append((number, stripped))
    if not lines:
        raise AerodynamicTableError(f'{path}: empty aerodynamic table (no header, no data)')
    return lines


def _parse_number(path: Path, line: int, cell: str, what: str, limit: float) -> float:
    """A finite number within +-``limit``: a larger one is no coefficient (or breakpoint) of
    a table, and the differences interpolation takes of such numbers overflow to inf."""
    try:
        value = float(cell)
    except ValueError:
        raise AerodynamicTableError(f'{path}:{line}: {what} {cell.strip()!r} is not a number') \
            from None
    if not math.isfinite(value):
        raise AerodynamicTableError(f'{path}:{line}: {what} is {cell.strip()}, must be finite')
    if abs(value) > limit:
        raise AerodynamicTableError(f'{path}:{line}: {what} {value:g} is beyond +-{limit:g}')
    return value


def _check_increasing(path: Path, line: int, values: list[float], what: str) -> None:
    for earlier, later in zip(values, values[1:]):
        if later <= earlier:
            raise AerodynamicTableError(
                f'{path}:{line}: {what} breakpoints must be strictly increasing '
                f'({earlier:g} then {later:g})')


def _read_table_2d(path: Path, name: str) -> _Table2D:
    lines = _content_lines(path)
    header_line, header = lines[0]
    cells = [cell.strip() for cell in header.split(',')]
    if cells[0] != _TWO_D_HEADER:
        raise AerodynamicTableError(
            f'{path}:{header_line}: header must start with {_TWO_D_HEADER!r}, got {cells[0]!r}')
    machs = [_parse_number(path, header_line, cell, 'Mach breakpoint', MAX_MACH)
             for cell in cells[1:]]
    if len(machs) < 2:
        raise AerodynamicTableError(f'{path}:{header_line}: need at least two Mach breakpoints')
    _check_increasing(path, header_line, machs, 'Mach')
    alphas, rows = [], []
    for line, text in lines[1:]:
        row = text.split(',')
        if len(row) != len(cells):
            raise AerodynamicTableError(
                f'{path}:{line}: ragged row: {len(row)} cells, header has {len(cells)}')
        alpha = _parse_number(path, line, row[0], 'alpha_deg breakpoint', MAX_ANGLE_DEG)
        if alphas and alpha <= alphas[-1]:
            raise AerodynamicTableError(
                f'{path}:{line}: alpha_deg breakpoints must be strictly increasing '
                f'({alphas[-1]:g} then {alpha:g})')
        alphas.append(alpha)
        rows.append([_parse_number(path, line, cell, f'{name} value', MAX_ABS_COEFFICIENT)
                     for cell in row[1:]])
    if len(alphas) < 2:
        raise AerodynamicTableError(f'{path}: need at least two alpha_deg rows, '
                                    f'found {len(alphas)}')
    return _Table2D(name, alphas, machs, rows)


def _read_table_1d(path: Path, name: str) -> _Table1D:
    lines = _content_lines(path)
    header_line, header = lines[0]
    cells = tuple(cell.strip() for cell in header.split(','))
    if cells != _ONE_D_HEADER:
        raise AerodynamicTableError(
            f'{path}:{header_line}: header must be {",".join(_ONE_D_HEADER)!r}, got {header!r}')
    betas, values = [], []
    for line, text in lines[1:]:
        row = text.split(',')
        if len(row) != 2:
            raise AerodynamicTableError(f'{path}:{line}: ragged row: {len(row)} cells, '
                                        f'header has 2')
        beta = _parse_number(path, line, row[0], 'beta_deg breakpoint', MAX_ANGLE_DEG)
        if betas and beta <= betas[-1]:
            raise AerodynamicTableError(
                f'{path}:{line}: beta_deg breakpoints must be strictly increasing '
                f'({betas[-1]:g} then {beta:g})')
        betas.append(beta)
        values.append(_parse_number(path, line, row[1], f'{name} value', MAX_ABS_COEFFICIENT))
    if len(betas) < 2:
        raise AerodynamicTableError(f'{path}: need at least two beta_deg rows, found {len(betas)}')
    return _Table1D(name, betas, values)


class TableAerodynamics(AerodynamicModel):
    """CL(alpha, Mach), CD(alpha, Mach) bilinear and CY(beta) linear, from CSV tables.

    Out-of-range queries are clamped and reported once (module docstring).
    """

    def __init__(self, lift: _Table2D, drag: _Table2D, side_force: _Table1D,
                 on_out_of_range: Callable[[str], None] | None = None,
                 source: str = ''):
        self._lift = lift
        self._drag = drag
        self._side_force = side_force
        self._on_out_of_range = on_out_of_range
        self._reported: set[tuple[str, str, str]] = set()
        self.out_of_range_queries = 0
        self.source = source
        # CL and CD share the angles of attack a run may fly: where both have data.
        self.alpha_range_deg = (max(lift.row_breakpoints[0], drag.row_breakpoints[0]),
                                min(lift.row_breakpoints[-1], drag.row_breakpoints[-1]))

    # Clamp one coordinate; returns (index of the lower breakpoint, fraction).
    def _locate(self, breakpoints: list[float], value: float, table: str, axis: str,
                unit_text: str) -> tuple[int, float]:
        last = len(breakpoints) - 1
        if value < breakpoints[0] or value > breakpoints[last]:
            self._report(table, axis, value, breakpoints, unit_text)
            if value < breakpoints[0]:
                return 0, 0.0
            return last - 1, 1.0
        index = bisect.bisect_right(breakpoints, value) - 1
        if index >= last:
            index = last - 1                      # exactly on the top breakpoint
        low = breakpoints[index]
        return index, (value - low) / (breakpoints[index + 1] - low)

    def _report(self, table: str, axis: str, value: float, breakpoints: list[float],
                unit_text: str) -> None:
        self.out_of_range_queries += 1
        side = 'below' if value < breakpoints[0] else 'above'
        key = (table, axis, side)
        if key in self._reported:
            return
        self._reported.add(key)
        message = (f'aerodynamic table {table}: {axis} = {value:.6g}{unit_text} is {side} the '
                   f'table range [{breakpoints[0]:g}, {breakpoints[-1]:g}]{unit_text}; clamped '
                   f'to the edge (reported once per table, axis and side)')
        if self._on_out_of_range is not None:
            self._on_out_of_range(message)
        else:
            warnings.warn(message, AerodynamicRangeWarning, stacklevel=4)

    def _interpolate_2d(self, table: _Table2D, alpha_deg: float, mach: float) -> float:
        row, row_fraction = self._locate(table.row_breakpoints, alpha_deg, table.name,
                                         'alpha', ' deg')
        column, column_fraction = self._locate(table.column_breakpoints, mach, table.name,
                                               'Mach', '')
        lower_row = table.values[row]
        upper_row = table.values[row + 1]
        lower = lower_row[column] + column_fraction * (lower_row[column + 1] - lower_row[column])
        upper = upper_row[column] + column_fraction * (upper_row[column + 1] - upper_row[column])
        return lower + row_fraction * (upper - lower)

    def coefficients(self, alpha_rad, beta_rad, mach):
        _require_finite_inputs(alpha_rad, beta_rad, mach)
        alpha_deg = math.degrees(alpha_rad)
        lift = self._interpolate_2d(self._lift, alpha_deg, mach)
        drag = self._interpolate_2d(self._drag, alpha_deg, mach)
        table = self._side_force
        index, fraction = self._locate(table.breakpoints, math.degrees(beta_rad), table.name,
                                       'beta', ' deg')
        side = table.values[index] + fraction * (table.values[index + 1] - table.values[index])
        return lift, drag, side


def load_table_aerodynamics(cl_path, cd_path, cy_path,
                            on_out_of_range: Callable[[str], None] | None = None
                            ) -> TableAerodynamics:
    """Read the three CSV tables (format in the module docstring)."""
    cl_path, cd_path, cy_path = Path(cl_path), Path(cd_path), Path(cy_path)
    return TableAerodynamics(_read_table_2d(cl_path, 'CL'), _read_table_2d(cd_path, 'CD'),
                             _read_table_1d(cy_path, 'CY'), on_out_of_range,
                             source=f'{cl_path}, {cd_path}, {cy_path}')


def load_default_aerodynamics(directory=DEFAULT_TABLE_DIRECTORY,
                              on_out_of_range: Callable[[str], None] | None = None
                              ) -> TableAerodynamics:
    """The shipped winged-cone tables ``default_CL/CD/CY.csv`` from ``directory``."""
    directory = Path(directory)
    cl_name, cd_name, cy_name = DEFAULT_TABLE_FILES
    return load_table_aerodynamics(directory / cl_name, directory / cd_name,
                                   directory / cy_name, on_out_of_range)


# ------------------------------------------------------- table generation
_SOURCE_COMMENT = (
    '# source: NASA Langley winged-cone generic hypersonic vehicle (Shaughnessy et al.,\n'
    '#   NASA TM-102610, 1990) curve fits as published by Wang & Stengel, JGCD 23(4), 2000,\n'
    '#   and Xu, Mirmirani & Ioannou, JGCD 27(5), 2004; reference area 334.73 m^2 (3603 ft^2).\n'
    '# The fit has NO Mach dependence (made about Mach 15): every Mach column is identical.\n'
    '# Generated by rlv_plant.aerodynamics.write_default_tables; format: aerodynamics.py '
    'docstring.\n')


def _format(value: float) -> str:
    return f'{value:.10g}'


def write_default_tables(directory=DEFAULT_TABLE_DIRECTORY,
                         model: AnalyticAerodynamics | None = None) -> tuple[Path, Path, Path]:
    """Write default_CL/CD/CY.csv sampled from ``model`` on the DEFAULT_* grids."""
    model = model or AnalyticAerodynamics()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = tuple(directory / name for name in DEFAULT_TABLE_FILES)
    fits = {'CL': ('CL = 0.6203 alpha (alpha in rad)', 0),
            'CD': ('CD = 0.6450 alpha^2 + 0.0043378 alpha + 0.003772 (alpha in rad)', 1)}
    for path, name in zip(paths[:2], ('CL', 'CD')):
        formula, component = fits[name]
        lines = [f'# {name}(alpha, Mach), dimensionless; rows alpha_deg (deg), '
                 f'columns Mach (-)\n', f'# {formula}\n', _SOURCE_COMMENT,
                 ','.join([_TWO_D_HEADER] + [_format(m) for m in DEFAULT_MACH]) + '\n']
        for alpha_deg in DEFAULT_ALPHA_DEG:
            values = [model.coefficients(math.radians(alpha_deg), 0.0, mach)[component]
                      for mach in DEFAULT_MACH]
            lines.append(','.join([_format(alpha_deg)] + [_format(v) for v in values]) + '\n')
        path.write_text(''.join(lines), encoding='utf-8')
    lines = ['# CY(beta), dimensionless; rows beta_deg (deg)\n',
             f'# CY = CY_beta beta, CY_beta = {_format(model.side_force_slope_per_rad)} /rad: '
             'OUR ASSUMPTION, no published\n',
             '#   side-force derivative for this vehicle was found (see aerodynamics.py).\n',
             '# No Mach or alpha dependence.\n',
             ','.join(_ONE_D_HEADER) + '\n']
    for beta_deg in DEFAULT_BETA_DEG:
        side = model.coefficients(0.0, math.radians(beta_deg), 10.0)[2]
        lines.append(f'{_format(beta_deg)},{_format(side)}\n')
    paths[2].write_text(''.join(lines), encoding='utf-8')
    return paths
