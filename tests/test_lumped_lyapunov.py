"""Largest Lyapunov exponent (Benettin) on Lorenz, a periodic gear regime and a chaotic one.

Measured: Lorenz 0.899 (T = 1000, dt = 0.005; Sprott 0.9056); [Backside-6DOF] pair at 5000 rpm
-27.9 1/s against the least-damped linearised eigenvalue -28.14 1/s; clearance oscillator in
permanent contact -0.0500 (= -zeta exactly, the motion is linear); chaotic clearance regime
(zeta 0.05, F_m 0.1, F_a 0.4, Omega 0.9) +0.096 (+0.097 at half the step), 298 distinct
Poincare points in 300 periods.
"""

import math

import numpy as np
import pytest
from numba import njit
from scipy.linalg import eig

from conftest import CASES
from nlrom.case import load_case
from nlrom.lumped.clearance import clearance_parameters, integrate_clearance, simulate_clearance
from nlrom.lumped.model import helical_pair_model
from nlrom.lumped.lyapunov import gear_pair_advance, gear_pair_weights, largest_lyapunov_exponent


@njit
def _lorenz(y):
    return np.array([10.0 * (y[1] - y[0]), y[0] * (28.0 - y[2]) - y[1], y[0] * y[1] - 8.0 / 3.0 * y[2]])


@njit
def _lorenz_advance(state, duration, dt):
    y = state.copy()
    for _ in range(int(round(duration / dt))):
        k1 = _lorenz(y)
        k2 = _lorenz(y + 0.5 * dt * k1)
        k3 = _lorenz(y + 0.5 * dt * k2)
        k4 = _lorenz(y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def test_lorenz_exponent():
    result = largest_lyapunov_exponent(
        lambda s, t, d: _lorenz_advance(s, d, 0.005), [1.0, 1.0, 1.0], 0.5, 2000, transient_intervals=20
    )
    assert result.exponent == pytest.approx(0.9056, abs=0.02)


def test_periodic_gear_regime_is_negative_and_matches_least_damped_mode():
    """[Backside-6DOF] pair at 5000 rpm stays in contact: a linear time-periodic system whose largest
    exponent is close to the largest real part of the linearised damped eigenvalues."""
    model = helical_pair_model(load_case(CASES / "helical_backside.toml"))
    mass, stiffness, damping = model.matrices_6dof()
    state_matrix = np.block(
        [[np.zeros((6, 6)), np.eye(6)], [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]]
    )
    values = eig(state_matrix)[0]
    least_damped = np.sort(values[np.abs(values) > 1.0].real)[-1]  # drop the rigid-body pair
    speed = 5000 * math.pi / 30
    period = 2 * math.pi / (model.pinion_teeth * speed)
    result = largest_lyapunov_exponent(
        gear_pair_advance(model, speed, period / 32),
        model.static_state(),
        period,
        3000,
        transient_intervals=500,
        weights=gear_pair_weights(model, speed),
    )
    assert result.exponent < 0
    assert result.exponent == pytest.approx(least_damped, rel=0.1)


def _clearance_advance(params, steps=200):
    period = 2 * math.pi / params[4]
    out = np.empty((steps + 1, 2))

    def advance(state, t_start, duration):
        integrate_clearance(state[0], state[1], t_start, period / steps, steps, params, out)
        return out[-1].copy()

    return advance, period


def test_clearance_oscillator_in_contact_has_exponent_minus_zeta():
    params = clearance_parameters(zeta=0.05, mean_force=0.1, force_amplitude=0.05, frequency=0.5)
    advance, period = _clearance_advance(params)
    result = largest_lyapunov_exponent(advance, [1.1, 0.0], period, 300, transient_intervals=100)
    assert result.exponent == pytest.approx(-0.05, rel=0.01)


def test_chaotic_clearance_regime_is_positive():
    """Double-sided impacts (Kahraman & Singh parameters zeta 0.05, F_m 0.1, F_a 0.4, Omega 0.9):
    a positive exponent, and a Poincare section that is not a short periodic orbit."""
    params = clearance_parameters(zeta=0.05, mean_force=0.1, force_amplitude=0.4, frequency=0.9)
    advance, period = _clearance_advance(params)
    result = largest_lyapunov_exponent(advance, [1.1, 0.0], period, 1000, transient_intervals=300)
    assert result.exponent > 0.05
    _, states = simulate_clearance(params, 600, 200)
    section = states[200 * 300 :: 200, 0]
    assert len(np.unique(np.round(section, 4))) > 200
    assert section.min() < -1 and section.max() > 1
