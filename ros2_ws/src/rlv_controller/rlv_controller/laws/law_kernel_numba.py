"""The numba side of ``kernel_law`` (imported by ``kernel_law.compiled_kernels`` only).

Every function of ``law_kernel`` compiled unchanged, each calling its callees' compiled
versions (one shared namespace), cached on disk (``NUMBA_CACHE_DIR``). No fast-math: the
compiled arithmetic is the pure one's, bit for bit.
"""

from __future__ import annotations

import types

import numba

from rlv_controller.laws import law_kernel

_scope = dict(vars(law_kernel))
for _name, _function in vars(law_kernel).items():
    if isinstance(_function, types.FunctionType) and _function.__module__ == law_kernel.__name__:
        _scope[_name] = numba.njit(cache=True, error_model='numpy')(types.FunctionType(
            _function.__code__, _scope, _name, _function.__defaults__, _function.__closure__))

STEPS = {name: _scope[name] for name in ('abftsmc_step', 'cabftsmc_step', 'bosmc_step')}
