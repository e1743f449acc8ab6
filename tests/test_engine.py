"""The kernel mechanism (nlrom.engine): a twin runs no compiled code, and a bad engine names the
key, the value and the choices at every entry point. The twins' equality with the kernels is held
where each kernel is tested (test_dynamics, test_lumped_*, test_fe_elements)."""

import types

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

from nlrom.errors import NlromInputError
from nlrom.dynamics.stepper import _dense_columns, _solve_columns, integrate, run_steps
from nlrom.engine import python_twin
from nlrom.fe.elements import element_mass_matrices
from nlrom.lumped.clearance import clearance_parameters, simulate_clearance


def test_a_twin_reaches_only_twins_across_modules():
    """run_steps' twin with the dense solve: every kernel it reaches, in its module or another
    (illinois_step in nlrom.bracketing), is a plain Python function; the solve is replaced."""
    twin = python_twin(run_steps, {_solve_columns: _dense_columns})
    reached, todo = {}, [twin]
    while todo:
        function = todo.pop()
        for name in function.__code__.co_names:
            value = function.__globals__.get(name)
            assert not isinstance(value, CPUDispatcher), f"{function.__name__} calls the compiled {name}"
            if isinstance(value, types.FunctionType) and name not in reached:
                reached[name] = value
                todo.append(value)
    assert {"_geometry", "_trial", "_flank_dashpots", "_equilibrium_acceleration", "illinois_step"} <= set(reached)
    assert reached["_solve_columns"] is _dense_columns


@pytest.mark.parametrize(
    "run",
    [
        lambda engine: integrate(None, None, np.zeros(1), engine=engine),
        lambda engine: element_mass_matrices(np.zeros((0, 6, 2)), "tri6", np.zeros(0), engine=engine),
        lambda engine: simulate_clearance(clearance_parameters(0.05, 0.1, 0.1, 0.85), 1, engine=engine),
    ],
    ids=["stepper", "fe", "clearance"],
)
def test_bad_engine_names_the_key_the_value_and_the_choices(run):
    with pytest.raises(NlromInputError, match=r"^engine = 'fast': must be one of 'numba', 'python'$"):
        run("fast")
