"""Largest Lyapunov exponent by Benettin's two-trajectory renormalisation.

A reference trajectory x(t) and a neighbour x(t) + d(t), |d(0)| = d0, are advanced together
over intervals of length tau; after each interval the separation is measured in the weighted
norm |W d| and the neighbour is pulled back along d to the distance d0 (Benettin, Galgani,
Giorgilli, Strelcyn 1980; Sprott, Chaos and Time-Series Analysis, 2003, sec. 5.6):

    lambda_max = 1 / (n tau) sum_{i=1..n} ln(|W d_i| / d0).

The weights make a state with mixed units (m, m/s) dimensionless; d0 must be small against
the attractor and large against round-off (1e-8 of the weighted scale is the usual choice).
For non-autonomous systems (mesh stiffness, excitation) ``advance`` receives the start time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class LyapunovResult:
    exponent: float  #: 1/s in the time unit of ``advance``
    running: np.ndarray  #: running estimate after each interval
    interval: float


def largest_lyapunov_exponent(
    advance: Callable[[np.ndarray, float, float], np.ndarray],
    state0,
    interval: float,
    intervals: int,
    separation: float = 1e-8,
    transient_intervals: int = 0,
    weights=None,
    t0: float = 0.0,
) -> LyapunovResult:
    """Benettin's estimate of the largest exponent.

    Parameters
    ----------
    advance : callable ``(state, t_start, duration) -> state`` integrating the system.
    state0 : initial state; ``transient_intervals`` intervals are run first and discarded.
    interval : renormalisation interval tau.
    weights : per-component scale W (default 1), so that |W d| is dimensionless.
    """
    state = np.asarray(state0, float).copy()
    w = np.ones_like(state) if weights is None else np.asarray(weights, float)
    t = t0
    for _ in range(transient_intervals):
        state = advance(state, t, interval)
        t += interval
    direction = np.ones_like(state) / w
    direction *= separation / np.linalg.norm(w * direction)
    neighbour = state + direction
    total, running = 0.0, np.empty(intervals)
    for i in range(intervals):
        state = advance(state, t, interval)
        neighbour = advance(neighbour, t, interval)
        t += interval
        delta = neighbour - state
        distance = float(np.linalg.norm(w * delta))
        if not distance > 0 or not math.isfinite(distance):
            raise FloatingPointError(f"separation became {distance} after {i + 1} intervals")
        total += math.log(distance / separation)
        running[i] = total / ((i + 1) * interval)
        neighbour = state + delta * (separation / distance)
    return LyapunovResult(running[-1], running, interval)


def gear_pair_advance(model, speed: float, time_step: float):
    """``advance`` for the 6-DOF pair at constant pinion speed: the mesh phase of the chunk
    starts at z_p Omega t_start."""
    from nlrom.lumped.model import simulate

    def advance(state, t_start, duration):
        result = simulate(
            model,
            duration,
            time_step,
            speed_start=speed,
            state0=state,
            record_every=int(round(duration / time_step)),
            phase_start=model.pinion_teeth * speed * t_start,
        )
        return result.state[-1]

    return advance


def gear_pair_weights(model, speed: float) -> np.ndarray:
    """Weights of the 10-state: 1/b_ref on displacements, 1/(b_ref omega_max) on velocities,
    b_ref = 1 um and omega_max the highest natural frequency."""
    omega = 2 * math.pi * float(model.natural_frequencies().max())
    reference = 1e-6
    return np.concatenate([np.full(5, 1 / reference), np.full(5, 1 / (reference * omega))])
