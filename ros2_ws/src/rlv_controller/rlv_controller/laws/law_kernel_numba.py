"""The numba side of ``kernel_law`` (imported by ``kernel_law.compiled_kernels`` only).

Every function of ``law_kernel`` and ``law_kernel_ndi`` compiled unchanged, each calling its
callees' compiled versions (one shared namespace), cached on disk (``NUMBA_CACHE_DIR``). No
fast-math: the compiled arithmetic is the pure one's, bit for bit.
"""

from __future__ import annotations

import types

import numba

from rlv_controller.laws import law_kernel, law_kernel_ndi

# The kernel modules share one namespace (law_kernel_ndi calls law_kernel's functions);
# their names are distinct.
_MODULES = (law_kernel, law_kernel_ndi)
_scope: dict = {}
for _module in _MODULES:
    _scope.update(vars(_module))
for _module in _MODULES:
    for _name, _function in vars(_module).items():
        if isinstance(_function, types.FunctionType) and _function.__module__ == _module.__name__:
            _scope[_name] = numba.njit(cache=True, error_model='numpy')(types.FunctionType(
                _function.__code__, _scope, _name, _function.__defaults__, _function.__closure__))

STEPS = {name: _scope[name] for name in ('abftsmc_step', 'cabftsmc_step', 'bosmc_step',
                                         *law_kernel_ndi.KERNEL_STEPS)}
