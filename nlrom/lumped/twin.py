"""The pure numpy/Python twin of the compiled kernels.

:func:`python_kernels` executes the source of a kernel module with an identity decorator in
place of ``numba.njit``, so the twin is the same algorithm run by the interpreter: the tests
compare it with the compiled kernels to round-off, which catches any difference numba's
compilation makes (types, integer division, aliasing). Its accuracy as an integrator is
checked separately against scipy's ``solve_ivp``.
"""
from __future__ import annotations

import importlib.util
import types
from functools import lru_cache


@lru_cache(maxsize=None)
def python_kernels(module_name: str = "nlrom.lumped.kernels") -> types.ModuleType:
    """A module object with the kernels of ``module_name`` as plain Python functions."""
    spec = importlib.util.find_spec(module_name)
    source = spec.loader.get_source(module_name)
    twin = types.ModuleType(module_name + "_python_twin")
    twin.__dict__["_TWIN_JIT"] = lambda function: function
    exec(compile(source, spec.origin, "exec"), twin.__dict__)
    return twin
