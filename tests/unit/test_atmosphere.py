"""US Standard Atmosphere 1976 against the standard's published tables.

Reference numbers are the standard's (NOAA-S/T 76-1562, NASA-TM-X-74335):
Table I (geometric altitude) for T, P, rho, speed of sound, and Table 4 for
the layer bases (geopotential). "4 significant digits" means a relative
error below 5e-4. Rows at and above 86 km are interpolation nodes of the
model (see atmosphere.py), except 102 km, checked separately.
"""

import math

import numpy as np
import pytest

from rlv_plant.atmosphere import (
    MAX_ALTITUDE_M,
    MIN_ALTITUDE_M,
    AtmosphereState,
    atmosphere,
    atmosphere_arrays,
    geometric_from_geopotential_m,
    geopotential_from_geometric_m,
)

FOUR_SIGNIFICANT_DIGITS = 5e-4

# Table I, geometric km: (T K, P Pa, rho kg/m^3, speed of sound m/s or None).
TABLE_I = {
    0: (288.15, 1.01325e5, 1.2250, 340.29),
    5: (255.68, 5.4048e4, 7.3643e-1, 320.55),
    10: (223.25, 2.6500e4, 4.1351e-1, 299.53),
    11: (216.77, 2.2700e4, 3.6480e-1, 295.15),
    15: (216.65, 1.2111e4, 1.9476e-1, 295.07),
    20: (216.65, 5.5293e3, 8.8910e-2, 295.07),
    25: (221.55, 2.5492e3, 4.0084e-2, 298.39),
    30: (226.51, 1.1970e3, 1.8410e-2, 301.71),
    32: (228.49, 8.8906e2, 1.3555e-2, 303.02),
    40: (250.35, 2.8714e2, 3.9957e-3, 317.19),
    50: (270.65, 7.9779e1, 1.0269e-3, 329.80),
    60: (247.02, 2.1958e1, 3.0968e-4, 315.07),
    70: (219.59, 5.2209e0, 8.2829e-5, 297.06),
    80: (198.64, 1.0524e0, 1.8458e-5, 282.54),
    86: (186.87, 3.7338e-1, 6.958e-6, 274.10),
    90: (186.87, 1.8359e-1, 3.416e-6, None),
    95: (188.42, 7.5966e-2, 1.393e-6, None),
    100: (195.08, 3.2011e-2, 5.604e-7, None),
    105: (208.84, 1.4477e-2, 2.325e-7, None),
    110: (240.00, 7.1042e-3, 9.708e-8, None),
    115: (300.00, 4.0096e-3, 4.289e-8, None),
    120: (360.00, 2.5382e-3, 2.222e-8, None),
}

# Table 4: layer bases, geopotential km' -> (molecular-scale T_M K, P Pa).
TABLE_4 = {
    0.0: (288.150, 101325.0),
    11.0: (216.650, 22632.06),
    20.0: (216.650, 5474.889),
    32.0: (228.650, 868.0187),
    47.0: (270.650, 110.9063),
    51.0: (270.650, 66.93887),
    71.0: (214.650, 3.956420),
    84.852: (186.946, 0.3733836),
}


def relative_errors(altitude_km):
    """{quantity: relative error} of the model against Table I at one altitude."""
    state = atmosphere(altitude_km * 1000.0)
    temperature, pressure, density, sound = TABLE_I[altitude_km]
    errors = {'temperature_K': state.temperature_K / temperature - 1.0,
              'pressure_Pa': state.pressure_Pa / pressure - 1.0,
              'density_kgpm3': state.density_kgpm3 / density - 1.0}
    if sound is not None:
        errors['speed_of_sound_mps'] = state.speed_of_sound_mps / sound - 1.0
    return errors


def worst_relative_errors():
    """{quantity: (worst |relative error|, altitude km)} over TABLE_I."""
    worst = {}
    for altitude_km in TABLE_I:
        for name, error in relative_errors(altitude_km).items():
            if abs(error) > worst.get(name, (-1.0, None))[0]:
                worst[name] = (abs(error), altitude_km)
    return worst


@pytest.mark.parametrize('altitude_km', sorted(TABLE_I))
def test_table_i_to_four_significant_digits(altitude_km):
    for name, error in relative_errors(altitude_km).items():
        assert abs(error) < FOUR_SIGNIFICANT_DIGITS, (altitude_km, name, error)


@pytest.mark.parametrize('geopotential_km', sorted(TABLE_4))
def test_table_4_layer_bases(geopotential_km):
    molecular_t, pressure = TABLE_4[geopotential_km]
    altitude_m = geometric_from_geopotential_m(geopotential_km * 1000.0)
    state = atmosphere(min(altitude_m, 86_000.0))
    assert state.pressure_Pa == pytest.approx(pressure, rel=2e-6)
    # rho = P M0 / (R* T_M) recovers the molecular-scale temperature.
    recovered_t = state.pressure_Pa * 28.9644 / (8314.32 * state.density_kgpm3)
    assert recovered_t == pytest.approx(molecular_t, abs=1e-3)


def test_geopotential_conversion_round_trips():
    for altitude_m in (-5000.0, 0.0, 11_019.0, 86_000.0, 120_000.0):
        assert geometric_from_geopotential_m(
            geopotential_from_geometric_m(altitude_m)) == pytest.approx(altitude_m, abs=1e-6)
    assert geopotential_from_geometric_m(86_000.0) == pytest.approx(84_852.05, abs=0.01)


def test_molar_mass_correction_gives_kinetic_temperature_80_to_86_km():
    # Table 8: M/M0 = 0.999579 at 86 km, so T = 186.946 K * 0.999579.
    assert atmosphere(86_000.0).temperature_K == pytest.approx(186.8673, abs=2e-4)
    assert atmosphere(80_000.0).temperature_K == pytest.approx(198.639, abs=1e-3)
    below, above = atmosphere(86_000.0 - 1e-6), atmosphere(86_000.0)
    assert below.temperature_K == pytest.approx(above.temperature_K, rel=1e-6)
    assert below.pressure_Pa == pytest.approx(above.pressure_Pa, rel=1e-9)
    assert below.density_kgpm3 == pytest.approx(above.density_kgpm3, rel=1e-9)
    # Speed of sound uses T_M: unchanged by the correction.
    assert below.speed_of_sound_mps == pytest.approx(above.speed_of_sound_mps, rel=1e-6)


def test_between_upper_nodes_within_documented_interpolation_error():
    # Table I at 102 km (not a node): P 2.3144e-2 Pa, rho 3.935e-7 kg/m^3.
    state = atmosphere(102_000.0)
    assert state.pressure_Pa == pytest.approx(2.3144e-2, rel=FOUR_SIGNIFICANT_DIGITS)
    assert state.density_kgpm3 == pytest.approx(3.935e-7, rel=FOUR_SIGNIFICANT_DIGITS)


def test_profile_is_monotonic_and_temperature_follows_table_5():
    altitudes = np.arange(MIN_ALTITUDE_M, MAX_ALTITUDE_M + 1.0, 25.0)
    arrays = atmosphere_arrays(altitudes)
    assert np.all(np.diff(arrays['pressure_Pa']) < 0.0)
    assert np.all(np.diff(arrays['density_kgpm3']) < 0.0)
    assert atmosphere(91_000.0).temperature_K == pytest.approx(186.8673, abs=1e-9)
    assert atmosphere(110_000.0).temperature_K == pytest.approx(240.0, abs=1e-3)
    assert atmosphere(116_000.0).temperature_K == pytest.approx(312.0, abs=1e-9)


def test_speed_of_sound_extension_above_86_km():
    # a = sqrt(gamma R* T / M) with Table II M = 26.20 kg/kmol at 120 km.
    assert atmosphere(120_000.0).speed_of_sound_mps == pytest.approx(
        math.sqrt(1.4 * 8314.32 * 360.0 / 26.20), rel=2e-4)


def test_vectorised_helper_matches_scalar_path():
    altitudes = np.linspace(MIN_ALTITUDE_M, MAX_ALTITUDE_M, 997)
    arrays = atmosphere_arrays(altitudes)
    for index, altitude_m in enumerate(altitudes):
        state = atmosphere(altitude_m)
        for name, values in arrays.items():
            assert values[index] == pytest.approx(getattr(state, name), rel=1e-12)


def test_returns_the_dataclass_and_accepts_the_range_ends():
    assert isinstance(atmosphere(0), AtmosphereState)
    atmosphere(MIN_ALTITUDE_M)
    atmosphere(MAX_ALTITUDE_M)
    assert atmosphere(-5000.0).temperature_K == pytest.approx(320.676, abs=0.01)


@pytest.mark.parametrize('altitude_m', [MIN_ALTITUDE_M - 1.0, MAX_ALTITUDE_M + 1.0,
                                        math.inf, -math.inf])
def test_out_of_range_raises(altitude_m):
    with pytest.raises(ValueError, match='outside the US Standard Atmosphere 1976'):
        atmosphere(altitude_m)
    with pytest.raises(ValueError, match='outside'):
        atmosphere_arrays([0.0, altitude_m])


def test_nan_raises():
    with pytest.raises(ValueError, match='NaN'):
        atmosphere(math.nan)
    with pytest.raises(ValueError, match='NaN'):
        atmosphere_arrays([1000.0, math.nan])


if __name__ == '__main__':
    for quantity, (error, altitude_km) in worst_relative_errors().items():
        print(f'{quantity:20s} worst relative error {error:.2e} at {altitude_km} km')
