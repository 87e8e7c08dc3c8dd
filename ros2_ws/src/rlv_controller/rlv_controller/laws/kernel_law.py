"""A law whose step is a ``law_kernel`` function: pure Python, or the same source compiled.

The class packs the validated gains into the kernel's flat parameter vector once, holds
the flat state, and calls the kernel once per step. ``kernel='compiled'`` runs the
numba-compiled kernel (``law_kernel_numba``; bit-identical to the pure one, which the
graph's controller node runs by default) where numba can be imported.
"""

from __future__ import annotations

import importlib.util
import os
import threading
from typing import ClassVar

import numpy as np

from rlv_controller.laws import law_kernel as K
from rlv_controller.laws.base import ControlLaw, ControlOutput
from rlv_controller.laws.filters import SecondOrderFilter

KERNELS = ('python', 'compiled')
_DEFAULT_CACHE_DIR = os.path.join(
    os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache'),
    'rlv_sil', 'numba')
_lock = threading.Lock()


def kernel_vector(at: int, values) -> dict[int, float]:
    """A 3-vector gain's three entries of the kernel parameters, from offset ``at``."""
    return {at + axis: float(value) for axis, value in enumerate(np.broadcast_to(values, (3,)))}


def compiled_kernels():
    """The compiled kernels by name (compiled, or loaded from numba's disk cache, once)."""
    with _lock:
        os.environ.setdefault('NUMBA_CACHE_DIR', _DEFAULT_CACHE_DIR)
        from rlv_controller.laws import law_kernel_numba
    return law_kernel_numba.STEPS


def compiled_available() -> bool:
    return importlib.util.find_spec('numba') is not None


class KernelLaw(ControlLaw):
    """Subclasses set ``KERNEL`` (a step's name in ``KERNEL_MODULE``, ``law_kernel`` unless
    a law lays out its own state and parameters, as ``law_kernel_ndi``) and implement
    ``kernel_parameters`` (offset -> value) and ``initial_state``."""

    KERNEL: ClassVar[str] = ''
    KERNEL_MODULE: ClassVar = K
    STATE_SIZE: ClassVar[int] = K.STATE_SIZE
    PARAMETER_SIZE: ClassVar[int] = K.PARAMETER_SIZE

    def __init__(self, params, nominal_inertia_kgm2, control_period_s, kernel: str = 'python'):
        if kernel not in KERNELS:
            raise ValueError(f'law kernel {kernel!r}: expected one of {", ".join(KERNELS)}')
        self.kernel = kernel if kernel == 'python' or compiled_available() else 'python'
        super().__init__(params, nominal_inertia_kgm2, control_period_s)
        values = [0.0] * self.PARAMETER_SIZE
        for offset, value in {**{K.P_J0 + index: value for index, value
                                 in enumerate(self.J0.ravel().tolist())},
                              K.P_PERIOD: self.dt, **self.kernel_parameters()}.items():
            values[offset] = float(value)
        p = self.params
        transitions = (self.filter_transitions(p['command_filter_natural_frequency_radps'],
                                               p['command_filter_damping'])
                       + self.filter_transitions(p['rate_filter_natural_frequency_radps'],
                                                 p['rate_filter_damping'])
                       + self.extra_transitions())
        if self.kernel == 'compiled':
            self._step = compiled_kernels()[self.KERNEL]
            self._parameters, self._transitions = np.array(values), np.array(transitions)
            self._out = np.zeros(K.OUTPUT_SIZE)
        else:
            self._step = getattr(self.KERNEL_MODULE, self.KERNEL)
            self._parameters, self._transitions = values, transitions
            self._out = [0.0] * K.OUTPUT_SIZE
        self.reset()

    def filter_transitions(self, natural_frequency_radps, damping_ratio) -> list[float]:
        return SecondOrderFilter(natural_frequency_radps, damping_ratio, self.dt).kernel_rows()

    def extra_transitions(self) -> list[float]:
        """A law's further filters' transitions, after the command and rate filters'."""
        return []

    def kernel_parameters(self) -> dict[int, float]:
        raise NotImplementedError

    def initial_state(self, state) -> None:
        """Set the estimates' initial values in a zeroed state."""

    def reset(self) -> None:
        if not hasattr(self, '_step'):
            return           # ControlLaw.__init__'s reset: the kernel is not bound yet
        state = [0.0] * self.STATE_SIZE
        self.initial_state(state)
        self._state = np.array(state) if self.kernel == 'compiled' else state

    def step_values(self, attitude_rad, body_rate_radps, command_rad) -> list[float]:
        """One period: the torque then the diagnostics of ``law_kernel.OUTPUTS``, flat."""
        sample = [*map(float, attitude_rad), *map(float, body_rate_radps),
                  *map(float, command_rad)]
        if self.kernel == 'compiled':
            self._step(self._state, self._parameters, self._transitions, np.array(sample),
                       self._out)
            return self._out.tolist()
        self._step(self._state, self._parameters, self._transitions, sample, self._out)
        return list(self._out)

    def step(self, attitude_rad, body_rate_radps, command_rad) -> ControlOutput:
        values = self.step_values(attitude_rad, body_rate_radps, command_rad)
        vectors = {name: np.array(values[3 * index:3 * index + 3])
                   for index, name in enumerate(K.OUTPUTS)}
        return ControlOutput(vectors.pop('torque'), vectors)
