"""US Standard Atmosphere 1976 from -5 km to 120 km geometric altitude (pure math/numpy).

Source: U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562 / NASA-TM-X-74335
(NTRS 19770009539), sections 1.2-1.3, Tables 4, 5, 8 and Table I. The model
is a function of GEOMETRIC altitude Z above mean sea level, like the plant's
``altitude_m``.

Below 86 km (sections 1.2.1-1.2.5), with the standard's constants
g0 = 9.80665 m/s^2, R* = 8314.32 J/(kmol K), M0 = 28.9644 kg/kmol,
r0 = 6 356 766 m, T0 = 288.15 K, P0 = 101 325 Pa::

    H     = r0 Z / (r0 + Z)                          geopotential altitude, m'
    T_M   = T_b + L_b (H - H_b)                      molecular-scale temperature
    P     = P_b (T_b / T_M) ** (g0 M0 / (R* L_b))    if L_b != 0
    P     = P_b exp(-g0 M0 (H - H_b) / (R* T_b))     if L_b == 0
    rho   = P M0 / (R* T_M)
    a     = sqrt(gamma R* T_M / M0),  gamma = 1.4
    T     = T_M M / M0                               kinetic temperature

with the seven layers H_b = 0, 11, 20, 32, 47, 51, 71 km' (top 84.852 km')
and L_b = -6.5, 0, +1.0, +2.8, 0, -2.8, -2.0 K/km'. The layer-base pressures
P_b follow from P0 by the same equations (computed once at import).

Molecular-weight correction (the standard's Table 8): between 80 and 86 km
the mean molar mass falls from M0 to 0.999579 M0 as oxygen starts to
dissociate. INCLUDED here for the kinetic temperature only, T = T_M M/M0
with M/M0 interpolated linearly in Z between Table 8's 0.5 km entries. This
is what makes T continuous at 86 km with the upper-atmosphere 186.8673 K
(T_M there is 186.946 K). Pressure, density and speed of sound depend on
T_M alone (rho = P M0 / (R* T_M) = P M / (R* T)), so the correction does not
change them. Some transcriptions of Table I show the uncorrected T_M in
the 80-85.5 km rows, up to 0.079 K (4e-4) above our kinetic T; at 86 km and
above the table's T is kinetic (186.87 K) and agrees with ours.

86-120 km (section 1.2.6 and Table 5): the kinetic temperature is the
standard's defining profile::

    86 <= Z <= 91 km    T = 186.8673 K
    91 <  Z <= 110 km   T = Tc + A sqrt(1 - ((Z - 91 km) / a)^2),
                        Tc = 263.1905 K, A = -76.3232 K, a = -19.9429 km
    110 < Z <= 120 km   T = 240 K + 12 K/km (Z - 110 km)

Pressure and density above 86 km come from the standard's diffusive
species model, which we do not integrate. Instead we interpolate between the
standard's tabulated pressures (table below: 0.5 km apart to 100 km, 1-2 km
above) along the hydrostatic shape d ln P / dZ = -M g / (R* T), with T from
Table 5, g = g0 (r0 / (r0 + Z))^2 and the molar mass M = rho R* T / P linear
between nodes, scaled so that every tabulated pressure is met exactly;
rho = P M / (R* T). This is evaluated once at import on a 50 m grid and the
scalar path interpolates that grid log-linearly. At the nodes the table is
reproduced exactly; between them the error is estimated at <~5e-4 (leave-
one-out on the nodes gives 1.6e-3 over doubled spacing; plain log-linear
interpolation of the nodes would give ~2e-3 near 105 km). The 86 km node is
the lower model's own value, so P and rho are continuous there (Table I
prints 3.7338e-1 Pa and 6.958e-6 kg/m^3; ours 0.373384 Pa, 6.95788e-6).
The speed of sound is not defined by the standard above 86 km (mean free
path no longer small); we extend it as a = sqrt(gamma P / rho)
= sqrt(gamma R* T / M) so the plant can still form a Mach number.

Domain: -5 km <= Z <= 120 km (``MIN_ALTITUDE_M``, ``MAX_ALTITUDE_M``). Outside it,
or for NaN, ``atmosphere`` raises ValueError: the run must not continue on an
extrapolated atmosphere.

``atmosphere(altitude_m)`` is the fast scalar path (``math`` only, ~2-3 us per call);
``atmosphere_arrays(altitudes_m)`` is the numpy version for plots and tests.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

STANDARD_GRAVITY_MPS2 = 9.80665
GAS_CONSTANT_JPKMOLK = 8314.32                  # R*, the standard's (not CODATA) value
SEA_LEVEL_MOLAR_MASS_KGPKMOL = 28.9644          # M0
EFFECTIVE_EARTH_RADIUS_M = 6_356_766.0          # r0, for geometric <-> geopotential
SEA_LEVEL_TEMPERATURE_K = 288.15
SEA_LEVEL_PRESSURE_PA = 101_325.0
HEAT_CAPACITY_RATIO = 1.4
MIN_ALTITUDE_M = -5_000.0
MAX_ALTITUDE_M = 120_000.0
LOWER_ATMOSPHERE_TOP_M = 86_000.0               # geometric; 84 852 m' geopotential

# g0 M0 / R*, K per geopotential metre: the hydrostatic exponent.
_HYDROSTATIC_CONSTANT_KPM = (STANDARD_GRAVITY_MPS2 * SEA_LEVEL_MOLAR_MASS_KGPKMOL
                             / GAS_CONSTANT_JPKMOLK)
_SPECIFIC_GAS_CONSTANT_JPKGK = GAS_CONSTANT_JPKMOLK / SEA_LEVEL_MOLAR_MASS_KGPKMOL

# Table 4: layer base geopotential altitude (m') and lapse rate (K/m').
_LAYER_BASE_GEOPOTENTIAL_M = (0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0)
_LAYER_LAPSE_RATE_KPM = (-0.0065, 0.0, 0.0010, 0.0028, 0.0, -0.0028, -0.0020)


def _layer_base_states() -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Base molecular-scale temperature (K) and pressure (Pa) of each layer."""
    temperatures = [SEA_LEVEL_TEMPERATURE_K]
    pressures = [SEA_LEVEL_PRESSURE_PA]
    for index in range(len(_LAYER_BASE_GEOPOTENTIAL_M) - 1):
        thickness = _LAYER_BASE_GEOPOTENTIAL_M[index + 1] - _LAYER_BASE_GEOPOTENTIAL_M[index]
        lapse = _LAYER_LAPSE_RATE_KPM[index]
        base_t, base_p = temperatures[-1], pressures[-1]
        top_t = base_t + lapse * thickness
        if lapse == 0.0:
            top_p = base_p * math.exp(-_HYDROSTATIC_CONSTANT_KPM * thickness / base_t)
        else:
            top_p = base_p * (base_t / top_t) ** (_HYDROSTATIC_CONSTANT_KPM / lapse)
        temperatures.append(top_t)
        pressures.append(top_p)
    return tuple(temperatures), tuple(pressures)


_LAYER_BASE_TEMPERATURE_K, _LAYER_BASE_PRESSURE_PA = _layer_base_states()
# Precomputed exponents g0 M0 / (R* L_b); None marks an isothermal layer.
_LAYER_EXPONENT = tuple(None if lapse == 0.0 else _HYDROSTATIC_CONSTANT_KPM / lapse
                        for lapse in _LAYER_LAPSE_RATE_KPM)

# Table 8: M/M0 at Z = 80.0, 80.5, ..., 86.0 km geometric.
_MOLAR_MASS_RATIO_START_M = 80_000.0
_MOLAR_MASS_RATIO_STEP_M = 500.0
_MOLAR_MASS_RATIO = (1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870,
                     0.999829, 0.999786, 0.999741, 0.999694, 0.999641, 0.999579)

# Table 5 kinetic-temperature profile above 86 km.
_ISOTHERMAL_TEMPERATURE_K = 186.8673
_ELLIPSE_START_M = 91_000.0
_ELLIPSE_CENTRE_TEMPERATURE_K = 263.1905
_ELLIPSE_TEMPERATURE_AXIS_K = -76.3232
_ELLIPSE_ALTITUDE_AXIS_M = -19_942.9
_LINEAR_START_M = 110_000.0
_LINEAR_START_TEMPERATURE_K = 240.0
_LINEAR_LAPSE_RATE_KPM = 0.012

# Standard's Table I pressures and densities above 86 km, geometric km. Rows
# marked (*) have no density in the transcription we checked: their density
# is P M / (R* T) with Table I pressure, Table II molar mass M (4 digits,
# so ~2e-4) and the Table 5 temperature. The 86 km row is replaced by the
# lower model's own value at import (continuity). Transcriptions cross-
# checked: NASA JSC Trick/CML std_atmos_1976 data (P, M at 86-120 km),
# PDAS Atmosphere1976 (Carmichael/Pietrobon: 86, 93, 100, 107, 114 km) and
# published Table I excerpts (86-100 km every 0.5 km; 105, 110, 115, 120 km).
#            Z km,  P Pa,       rho kg/m^3
_UPPER_TABLE = (
    (86.0, 3.7338e-1, 6.9580e-6),
    (86.5, 3.4163e-1, 6.3660e-6),
    (87.0, 3.1259e-1, 5.8240e-6),
    (87.5, 2.8602e-1, 5.3280e-6),
    (88.0, 2.6173e-1, 4.8750e-6),
    (88.5, 2.3951e-1, 4.4600e-6),
    (89.0, 2.1919e-1, 4.0810e-6),
    (89.5, 2.0060e-1, 3.7340e-6),
    (90.0, 1.8359e-1, 3.4160e-6),
    (90.5, 1.6804e-1, 3.1260e-6),
    (91.0, 1.5381e-1, 2.8600e-6),
    (91.5, 1.4078e-1, 2.6160e-6),
    (92.0, 1.2887e-1, 2.3930e-6),
    (92.5, 1.1798e-1, 2.1880e-6),
    (93.0, 1.0801e-1, 1.9997e-6),
    (93.5, 9.8896e-2, 1.8280e-6),
    (94.0, 9.0560e-2, 1.6700e-6),
    (94.5, 8.2937e-2, 1.5260e-6),
    (95.0, 7.5966e-2, 1.3930e-6),
    (95.5, 6.9592e-2, 1.2730e-6),
    (96.0, 6.3765e-2, 1.1620e-6),
    (96.5, 5.8439e-2, 1.0610e-6),
    (97.0, 5.3571e-2, 9.6850e-7),
    (97.5, 4.9122e-2, 8.8420e-7),
    (98.0, 4.5057e-2, 8.0710e-7),
    (98.5, 4.1342e-2, 7.3670e-7),
    (99.0, 3.7948e-2, 6.7250e-7),
    (99.5, 3.4846e-2, 6.1390e-7),
    (100.0, 3.2011e-2, 5.6041e-7),
    (101.0, 2.7192e-2, None),       # (*) M 28.30
    (103.0, 1.9742e-2, None),       # (*) M 28.10
    (105.0, 1.4477e-2, 2.3250e-7),  # another transcription has P 1.4481e-2
    (107.0, 1.0751e-2, 1.6426e-7),
    (109.0, 8.1142e-3, None),       # (*) M 27.39
    (110.0, 7.1042e-3, 9.7080e-8),
    (111.0, 6.2614e-3, None),       # (*) M 27.14
    (112.0, 5.5547e-3, None),       # (*) M 27.02
    (113.0, 4.9570e-3, None),       # (*) M 26.90
    (114.0, 4.4473e-3, 4.9752e-8),
    (115.0, 4.0096e-3, 4.2890e-8),
    (116.0, 3.6312e-3, None),       # (*) M 26.58
    (117.0, 3.3022e-3, None),       # (*) M 26.48
    (118.0, 3.0144e-3, None),       # (*) M 26.38
    (119.0, 2.7615e-3, None),       # (*) M 26.29
    (120.0, 2.5382e-3, 2.2220e-8),
)
# Table II mean molar mass (kg/kmol) for the (*) rows above.
_UPPER_TABLE_MOLAR_MASS = {101.0: 28.30, 103.0: 28.10, 109.0: 27.39, 111.0: 27.14,
                           112.0: 27.02, 113.0: 26.90, 116.0: 26.58, 117.0: 26.48,
                           118.0: 26.38, 119.0: 26.29}


@dataclass(frozen=True, slots=True)
class AtmosphereState:
    """Standard-atmosphere state at one geometric altitude.

    ``temperature_K`` is the kinetic temperature; ``speed_of_sound_mps`` above
    86 km is our extension (see module docstring).
    """

    temperature_K: float
    pressure_Pa: float
    density_kgpm3: float
    speed_of_sound_mps: float


def geopotential_from_geometric_m(altitude_m: float) -> float:
    """H = r0 Z / (r0 + Z), geopotential metres from geometric metres."""
    return EFFECTIVE_EARTH_RADIUS_M * altitude_m / (EFFECTIVE_EARTH_RADIUS_M + altitude_m)


def geometric_from_geopotential_m(geopotential_m: float) -> float:
    """Z = r0 H / (r0 - H), the inverse of ``geopotential_from_geometric_m``."""
    return EFFECTIVE_EARTH_RADIUS_M * geopotential_m / (EFFECTIVE_EARTH_RADIUS_M - geopotential_m)


def _lower_molecular_state(altitude_m: float) -> tuple[float, float]:
    """(T_M K, P Pa) below 86 km from the layer equations."""
    geopotential = EFFECTIVE_EARTH_RADIUS_M * altitude_m / (EFFECTIVE_EARTH_RADIUS_M + altitude_m)
    layer = bisect.bisect_right(_LAYER_BASE_GEOPOTENTIAL_M, geopotential) - 1
    if layer < 0:
        layer = 0                                   # -5..0 km continues the troposphere
    height_above_base = geopotential - _LAYER_BASE_GEOPOTENTIAL_M[layer]
    base_t = _LAYER_BASE_TEMPERATURE_K[layer]
    exponent = _LAYER_EXPONENT[layer]
    if exponent is None:
        return base_t, _LAYER_BASE_PRESSURE_PA[layer] * math.exp(
            -_HYDROSTATIC_CONSTANT_KPM * height_above_base / base_t)
    molecular_t = base_t + _LAYER_LAPSE_RATE_KPM[layer] * height_above_base
    return molecular_t, _LAYER_BASE_PRESSURE_PA[layer] * (base_t / molecular_t) ** exponent


def _molar_mass_ratio(altitude_m: float) -> float:
    """Table 8 M/M0, linear in Z; 1 below 80 km."""
    if altitude_m <= _MOLAR_MASS_RATIO_START_M:
        return 1.0
    position = (altitude_m - _MOLAR_MASS_RATIO_START_M) / _MOLAR_MASS_RATIO_STEP_M
    index = min(int(position), len(_MOLAR_MASS_RATIO) - 2)
    fraction = position - index
    return _MOLAR_MASS_RATIO[index] + fraction * (
        _MOLAR_MASS_RATIO[index + 1] - _MOLAR_MASS_RATIO[index])


def upper_kinetic_temperature_K(altitude_m: float) -> float:
    """Table 5 kinetic temperature for 86 km <= Z <= 120 km."""
    if altitude_m <= _ELLIPSE_START_M:
        return _ISOTHERMAL_TEMPERATURE_K
    if altitude_m <= _LINEAR_START_M:
        scaled = (altitude_m - _ELLIPSE_START_M) / _ELLIPSE_ALTITUDE_AXIS_M
        return _ELLIPSE_CENTRE_TEMPERATURE_K + _ELLIPSE_TEMPERATURE_AXIS_K * math.sqrt(
            max(0.0, 1.0 - scaled * scaled))
    return _LINEAR_START_TEMPERATURE_K + _LINEAR_LAPSE_RATE_KPM * (altitude_m - _LINEAR_START_M)


_UPPER_GRID_STEP_M = 50.0                       # every table node lies on this grid
_HYDROSTATIC_SUBSTEPS = 10                      # trapezoid sub-steps per grid step


def _upper_nodes():
    """Node altitudes (m), pressures (Pa) and mean molar masses (kg/kmol)."""
    altitudes, pressures, molar_masses = [], [], []
    for altitude_km, pressure, density in _UPPER_TABLE:
        altitude = altitude_km * 1000.0
        temperature = upper_kinetic_temperature_K(altitude)
        if altitude == LOWER_ATMOSPHERE_TOP_M:
            molecular_t, pressure = _lower_molecular_state(altitude)
            molar_mass = SEA_LEVEL_MOLAR_MASS_KGPKMOL * temperature / molecular_t
        elif density is None:
            molar_mass = _UPPER_TABLE_MOLAR_MASS[altitude_km]
        else:
            molar_mass = density * GAS_CONSTANT_JPKMOLK * temperature / pressure
        altitudes.append(altitude)
        pressures.append(pressure)
        molar_masses.append(molar_mass)
    return np.array(altitudes), np.array(pressures), np.array(molar_masses)


def _build_upper_grid():
    """ln P and ln rho on a 50 m grid from 86 to 120 km, through every table node.

    Between nodes ln P follows the hydrostatic shape d ln P / dZ = -M g / (R* T)
    (T from Table 5, g = g0 (r0 / (r0 + Z))^2, M linear between nodes), scaled
    so each interval ends exactly on the next tabulated pressure; rho = P M /
    (R* T). Plain log-linear interpolation across the 2 km steps would be off
    by ~0.2 % where T rises steeply (100-110 km); this shape is ~0.05 %.
    """
    node_altitude, node_pressure, node_molar_mass = _upper_nodes()
    fine = np.arange(LOWER_ATMOSPHERE_TOP_M, MAX_ALTITUDE_M + 1.0,
                     _UPPER_GRID_STEP_M / _HYDROSTATIC_SUBSTEPS)
    temperature = np.array([upper_kinetic_temperature_K(z) for z in fine])
    molar_mass = np.interp(fine, node_altitude, node_molar_mass)
    gravity = STANDARD_GRAVITY_MPS2 * (EFFECTIVE_EARTH_RADIUS_M
                                       / (EFFECTIVE_EARTH_RADIUS_M + fine)) ** 2
    inverse_scale_height = molar_mass * gravity / (GAS_CONSTANT_JPKMOLK * temperature)
    depth = np.concatenate(([0.0], np.cumsum(
        0.5 * (inverse_scale_height[1:] + inverse_scale_height[:-1]) * np.diff(fine))))
    node_depth = np.interp(node_altitude, fine, depth)
    interval = np.clip(np.searchsorted(node_altitude, fine, side='right') - 1,
                       0, len(node_altitude) - 2)
    weight = (depth - node_depth[interval]) / (node_depth[interval + 1] - node_depth[interval])
    # math.log, not np.log: numpy's vectorised log (SVML on AVX-512) may round otherwise.
    log_node_pressure = np.array([math.log(value) for value in node_pressure])
    log_pressure = log_node_pressure[interval] + weight * (
        log_node_pressure[interval + 1] - log_node_pressure[interval])
    log_density = log_pressure + np.array([math.log(value) for value in
                                           molar_mass / (GAS_CONSTANT_JPKMOLK * temperature)])
    keep = slice(None, None, _HYDROSTATIC_SUBSTEPS)
    return fine[keep], log_pressure[keep], log_density[keep]


_UPPER_GRID_ALTITUDE_M, _UPPER_GRID_LOG_PRESSURE, _UPPER_GRID_LOG_DENSITY = _build_upper_grid()
# Plain lists and per-step slopes for the scalar path.
_UPPER_LOG_PRESSURE = _UPPER_GRID_LOG_PRESSURE.tolist()
_UPPER_LOG_DENSITY = _UPPER_GRID_LOG_DENSITY.tolist()
_UPPER_LOG_PRESSURE_SLOPE = (np.diff(_UPPER_GRID_LOG_PRESSURE) / _UPPER_GRID_STEP_M).tolist()
_UPPER_LOG_DENSITY_SLOPE = (np.diff(_UPPER_GRID_LOG_DENSITY) / _UPPER_GRID_STEP_M).tolist()
_UPPER_LAST_STEP = len(_UPPER_LOG_PRESSURE_SLOPE) - 1


def _check_altitude(altitude_m: float) -> float:
    altitude = float(altitude_m)
    if math.isnan(altitude):
        raise ValueError('atmosphere: altitude is NaN')
    if not MIN_ALTITUDE_M <= altitude <= MAX_ALTITUDE_M:
        raise ValueError(
            f'atmosphere: altitude {altitude:.1f} m is outside the US Standard Atmosphere 1976 '
            f'model range [{MIN_ALTITUDE_M:.0f}, {MAX_ALTITUDE_M:.0f}] m (geometric)')
    return altitude


def atmosphere(altitude_m: float) -> AtmosphereState:
    """US Standard Atmosphere 1976 at geometric altitude ``altitude_m`` (m).

    Raises ValueError for NaN or outside [-5 km, 120 km].
    """
    altitude = _check_altitude(altitude_m)
    if altitude < LOWER_ATMOSPHERE_TOP_M:
        molecular_t, pressure = _lower_molecular_state(altitude)
        return AtmosphereState(
            molecular_t * _molar_mass_ratio(altitude), pressure,
            pressure / (_SPECIFIC_GAS_CONSTANT_JPKGK * molecular_t),
            math.sqrt(HEAT_CAPACITY_RATIO * _SPECIFIC_GAS_CONSTANT_JPKGK * molecular_t))
    height_above_top = altitude - LOWER_ATMOSPHERE_TOP_M
    node = int(height_above_top / _UPPER_GRID_STEP_M)
    if node > _UPPER_LAST_STEP:
        node = _UPPER_LAST_STEP                     # the 120 km end point itself
    height_above_node = height_above_top - node * _UPPER_GRID_STEP_M
    pressure = math.exp(_UPPER_LOG_PRESSURE[node]
                        + _UPPER_LOG_PRESSURE_SLOPE[node] * height_above_node)
    density = math.exp(_UPPER_LOG_DENSITY[node]
                       + _UPPER_LOG_DENSITY_SLOPE[node] * height_above_node)
    return AtmosphereState(upper_kinetic_temperature_K(altitude), pressure, density,
                           math.sqrt(HEAT_CAPACITY_RATIO * pressure / density))


def atmosphere_arrays(altitudes_m) -> dict[str, np.ndarray]:
    """Vectorised ``atmosphere``: dict of arrays keyed like AtmosphereState's fields.

    Same equations and the same ValueError rules (any offending element fails).
    """
    altitude = np.asarray(altitudes_m, dtype=float)
    if np.any(np.isnan(altitude)):
        raise ValueError('atmosphere: altitude is NaN')
    if altitude.size and (altitude.min() < MIN_ALTITUDE_M or altitude.max() > MAX_ALTITUDE_M):
        bad = altitude[(altitude < MIN_ALTITUDE_M) | (altitude > MAX_ALTITUDE_M)].flat[0]
        _check_altitude(bad)                        # raises with the standard message
    temperature = np.empty_like(altitude)
    pressure = np.empty_like(altitude)
    density = np.empty_like(altitude)
    sound = np.empty_like(altitude)

    lower = altitude < LOWER_ATMOSPHERE_TOP_M
    z = altitude[lower]
    geopotential = EFFECTIVE_EARTH_RADIUS_M * z / (EFFECTIVE_EARTH_RADIUS_M + z)
    layer = np.clip(np.searchsorted(_LAYER_BASE_GEOPOTENTIAL_M, geopotential, side='right') - 1,
                    0, None)
    base_h = np.asarray(_LAYER_BASE_GEOPOTENTIAL_M)[layer]
    base_t = np.asarray(_LAYER_BASE_TEMPERATURE_K)[layer]
    base_p = np.asarray(_LAYER_BASE_PRESSURE_PA)[layer]
    lapse = np.asarray(_LAYER_LAPSE_RATE_KPM)[layer]
    molecular_t = base_t + lapse * (geopotential - base_h)
    isothermal = lapse == 0.0
    safe_lapse = np.where(isothermal, 1.0, lapse)
    p_lower = np.where(
        isothermal,
        base_p * np.exp(-_HYDROSTATIC_CONSTANT_KPM * (geopotential - base_h) / base_t),
        base_p * (base_t / molecular_t) ** (_HYDROSTATIC_CONSTANT_KPM / safe_lapse))
    ratio_altitudes = _MOLAR_MASS_RATIO_START_M + _MOLAR_MASS_RATIO_STEP_M * np.arange(
        len(_MOLAR_MASS_RATIO))
    temperature[lower] = molecular_t * np.interp(z, ratio_altitudes, _MOLAR_MASS_RATIO)
    pressure[lower] = p_lower
    density[lower] = p_lower / (_SPECIFIC_GAS_CONSTANT_JPKGK * molecular_t)
    sound[lower] = np.sqrt(HEAT_CAPACITY_RATIO * _SPECIFIC_GAS_CONSTANT_JPKGK * molecular_t)

    upper = ~lower
    z = altitude[upper]
    p_upper = np.exp(np.interp(z, _UPPER_GRID_ALTITUDE_M, _UPPER_GRID_LOG_PRESSURE))
    rho_upper = np.exp(np.interp(z, _UPPER_GRID_ALTITUDE_M, _UPPER_GRID_LOG_DENSITY))
    scaled = (np.clip(z, _ELLIPSE_START_M, _LINEAR_START_M) - _ELLIPSE_START_M) \
        / _ELLIPSE_ALTITUDE_AXIS_M
    t_upper = np.where(
        z <= _LINEAR_START_M,
        _ELLIPSE_CENTRE_TEMPERATURE_K + _ELLIPSE_TEMPERATURE_AXIS_K * np.sqrt(
            np.maximum(0.0, 1.0 - scaled * scaled)),
        _LINEAR_START_TEMPERATURE_K + _LINEAR_LAPSE_RATE_KPM * (z - _LINEAR_START_M))
    temperature[upper] = np.where(z <= _ELLIPSE_START_M, _ISOTHERMAL_TEMPERATURE_K, t_upper)
    pressure[upper] = p_upper
    density[upper] = rho_upper
    sound[upper] = np.sqrt(HEAT_CAPACITY_RATIO * p_upper / rho_upper)
    return {'temperature_K': temperature, 'pressure_Pa': pressure,
            'density_kgpm3': density, 'speed_of_sound_mps': sound}
