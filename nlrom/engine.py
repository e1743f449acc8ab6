"""Compiled kernels and their plain-Python twins: one mechanism, one ``engine`` keyword.

:func:`kernel` compiles a function with ``numba.njit(cache=True)``; the dispatcher it returns
keeps the pure-Python function (``py_func``). :func:`python_twin` gives the twin of a kernel:
the same code object run by the interpreter, with every kernel it calls (a global of its
module made by :func:`kernel`, whichever module defined it) replaced by that kernel's twin,
recursively, so that no compiled code runs inside a twin. The tests hold each kernel to its twin,
which catches whatever numba's compilation changes (types, integer division, aliasing).

The public entry points that run kernels take ``engine="numba"`` (the compiled kernels) or
``engine="python"`` (their twins) and resolve it with :func:`select`.
"""

from __future__ import annotations

import functools
import types

from numba import njit

from nlrom.errors import NlromInputError

ENGINES = ("numba", "python")

_KERNELS: dict[int, object] = {}  #: id -> every dispatcher made by :func:`kernel` (they live as long as their modules)


def kernel(function=None, *, inline: bool = False):
    """``numba.njit(cache=True)(function)``, registered so that :func:`python_twin` can find it
    among the globals of the functions that call it. ``inline=True``: numba inlines it into its
    callers (``inline="always"``), for the small helpers of hot loops, whose calls and array
    arguments would otherwise cost reference counts."""
    if function is None:
        return lambda f: kernel(f, inline=inline)
    compiled = njit(cache=True, inline="always" if inline else "never")(function)
    _KERNELS[id(compiled)] = compiled
    return compiled


def check_engine(engine: str) -> str:
    """``engine`` itself if it is one of :data:`ENGINES`, else NlromInputError naming the choices."""
    if engine not in ENGINES:
        raise NlromInputError(f"engine = {engine!r}: must be one of " + ", ".join(repr(e) for e in ENGINES))
    return engine


def select(compiled, engine: str, replace: dict | None = None):
    """The kernel ``compiled`` for ``engine = "numba"``, its :func:`python_twin` (with
    ``replace``) for ``"python"``."""
    return compiled if check_engine(engine) == "numba" else python_twin(compiled, replace)


def python_twin(compiled, replace: dict | None = None):
    """The pure-Python twin of the kernel ``compiled``: its ``py_func`` with every kernel it
    calls, directly or through other kernels, as that kernel's twin. ``replace`` maps a kernel
    to the plain function its calls run instead (e.g. a reference solver in place of a fast
    one). The twins see their modules' globals as they were at the first call (cached)."""
    return _twin(compiled, tuple((id(k), f) for k, f in (replace or {}).items()))


@functools.lru_cache(maxsize=None)
def _twin(compiled, replace: tuple):
    substitutes = dict(replace)
    namespaces: dict[int, dict] = {}  #: id of a module's globals -> the twins' copy of them
    twins: dict[int, types.FunctionType] = {}  #: id of a kernel -> its twin

    def namespace(module_globals: dict) -> dict:
        key = id(module_globals)
        if key not in namespaces:
            namespaces[key] = copy = dict(module_globals)  # registered first: the module's kernels call each other
            for name, value in module_globals.items():
                if id(value) in substitutes:
                    copy[name] = substitutes[id(value)]
                elif _KERNELS.get(id(value)) is value:
                    copy[name] = twin(value)
        return namespaces[key]

    def twin(dispatcher) -> types.FunctionType:
        key = id(dispatcher)
        if key not in twins:
            function = dispatcher.py_func
            module_globals = namespace(function.__globals__)
            if key not in twins:  # namespace() makes the twins of its module's kernels
                twins[key] = functools.update_wrapper(
                    types.FunctionType(
                        function.__code__,
                        module_globals,
                        function.__name__,
                        function.__defaults__,
                        function.__closure__,
                    ),
                    function,
                )
        return twins[key]

    return twin(compiled)
