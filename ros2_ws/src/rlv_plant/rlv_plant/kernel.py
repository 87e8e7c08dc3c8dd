"""Compiled plant step: RK4 over one segment of the 6-DOF model (numba, cached on disk).

The equations are ``rlv_plant.six_dof``'s own scalar functions, compiled here;
this module adds only the lookups the compiled code cannot call in Python: the
standard atmosphere (``atmosphere.atmosphere``'s layers and upper grid) and the
bilinear aerodynamic tables (``TableAerodynamics``). It covers the configuration
the scenarios fly (translational motion, table aerodynamics, no aerodynamic
moments); any other configuration stays on the pure-Python path.

Anything unusual (an altitude outside the atmosphere, an aerodynamic query
outside a table, a non-finite result) makes the kernel give up on the segment:
the caller then repeats it on the pure-Python path, which reports, raises and
clamps exactly as before. A given segment therefore yields the same state on
both paths (``tests/unit/test_plant_kernel.py``).

The plant parameter ``kernel: compiled`` (``PlantConfig.kernel``) selects this
path (the default is pure Python: with one
sub-step per period the plant step is ~0.2 ms, less than numba's import and cache load at
every process start cost a 20 s run); numba's cache lives
in ``NUMBA_CACHE_DIR`` (default: the user cache directory, outside the source
tree), so only the first run on a machine compiles.
"""

from __future__ import annotations

import importlib.util
import os
import threading

import numpy as np

from rlv_plant import atmosphere as standard_atmosphere
from rlv_plant import six_dof
from rlv_plant.aerodynamics import ScaledAerodynamics, TableAerodynamics

KERNELS = ('python', 'compiled')
_DEFAULT_CACHE_DIR = os.path.join(
    os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache'),
    'rlv_sil', 'numba')


_lock = threading.Lock()


def load():
    """The compiled RK4 (compiling, or loading it from the disk cache, on first use)."""
    with _lock:
        os.environ.setdefault('NUMBA_CACHE_DIR', _DEFAULT_CACHE_DIR)
        from rlv_plant import kernel_numba
    return kernel_numba.rk4


def _atmosphere_arrays():
    a = standard_atmosphere
    return (np.array(a._LAYER_BASE_GEOPOTENTIAL_M), np.array(a._LAYER_LAPSE_RATE_KPM),
            np.array(a._LAYER_BASE_TEMPERATURE_K), np.array(a._LAYER_BASE_PRESSURE_PA),
            np.array([e if e is not None else 0.0 for e in a._LAYER_EXPONENT]),
            a.EFFECTIVE_EARTH_RADIUS_M, a._HYDROSTATIC_CONSTANT_KPM,
            a._SPECIFIC_GAS_CONSTANT_JPKGK, a.HEAT_CAPACITY_RATIO, a.LOWER_ATMOSPHERE_TOP_M)


def _tables_and_scales(aerodynamics):
    """(the table model, (CL, CD, CY) scales) of a table model, scaled or not."""
    if type(aerodynamics) is ScaledAerodynamics:
        return aerodynamics.model, aerodynamics.scales
    return aerodynamics, (1.0, 1.0, 1.0)


class CompiledStep:
    """The kernel bound to one SixDofModel; ``None`` from ``for_model`` if it cannot serve."""

    def __init__(self, model: six_dof.SixDofModel, state: np.ndarray):
        aero, scales = _tables_and_scales(model.aerodynamics)
        self.vehicle = (float(model.vehicle.mass_kg), float(model.vehicle.reference_area_m2))
        self.inertia = tuple(tuple(row) for row in model.inertia_rows)
        self.inertia_inv = tuple(tuple(row) for row in model.inertia_inv_rows)
        self.earth_rate = float(model.earth_rate)
        self.atmosphere = _atmosphere_arrays()
        self.aero = (np.array(aero._lift.row_breakpoints), np.array(aero._lift.column_breakpoints),
                     np.array(aero._side_force.breakpoints), np.array(aero._lift.values),
                     np.array(aero._drag.values), np.array(aero._side_force.values),
                     np.array(scales))
        self._rk4 = None
        # Load and dispatch once now, off the stepping path: the plant builds its
        # model before it waits for its peers, so this overlaps with discovery.
        self._warm_up = threading.Thread(target=self._call, daemon=True, name='plant-kernel',
                                         args=(state.copy(), np.zeros((1, 3, 3)), 1, 1e-6))
        self._warm_up.start()

    @staticmethod
    def for_model(model: six_dof.SixDofModel, state: np.ndarray, requested: str):
        """``requested``: one of ``KERNELS``; None unless 'compiled' can serve ``model``."""
        if requested not in KERNELS:
            raise ValueError(f'plant kernel {requested!r}: expected one of {", ".join(KERNELS)}')
        aero, _ = _tables_and_scales(model.aerodynamics)
        if (requested != 'compiled' or importlib.util.find_spec('numba') is None
                or not model.translational
                or not model.aerodynamic_forces or model.aerodynamic_moments
                or model.atmosphere is not standard_atmosphere.atmosphere
                or type(aero) is not TableAerodynamics
                or aero._lift.row_breakpoints != aero._drag.row_breakpoints
                or aero._lift.column_breakpoints != aero._drag.column_breakpoints):
            return None
        return CompiledStep(model, state)

    def integrate(self, state: np.ndarray, torque: np.ndarray, substeps: int, step_s: float):
        """(ok, state): ``torque`` is (substeps, 3, 3), total torque at t, t + h/2, t + h."""
        if self._warm_up is not None:
            self._warm_up.join()
            self._warm_up = None
        return self._call(state, torque, substeps, step_s)

    def _call(self, state, torque, substeps, step_s):
        if self._rk4 is None:
            self._rk4 = load()
        return self._rk4(state, torque, substeps, step_s, self.vehicle, self.inertia,
                      self.inertia_inv, self.earth_rate, self.atmosphere, self.aero)
