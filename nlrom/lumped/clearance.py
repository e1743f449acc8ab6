"""Single-DOF clearance (backlash) oscillator of a gear pair, Kahraman & Singh (1990) form.

Dimensionless (REFERENCES.md; J. Sound Vib. 142(1) 49-75), time tau = omega_n t, x = DTE / b:

    x'' + 2 zeta x' + (1 + kappa cos(Omega tau)) g(x) = F_m + F_a cos(Omega tau),
    g(x) = x - 1 (x > 1),  0 (|x| <= 1),  x + 1 (x < -1).

kappa is the stiffness modulation (0 for the purely external excitation used in the
frequency-response checks). Mesh damping acts in and out of contact here, as in Kahraman &
Singh's SDOF model (unlike the 6-DOF pair, whose damping is gated by contact).
The integrator is a fixed-step RK4 with the crossings of x = +-1 located inside the step by
regula falsi (same scheme as :mod:`nlrom.lumped.kernels`, written for the two-state system).
"""

from __future__ import annotations

import math

import numpy as np

from nlrom.engine import kernel, select

ZETA, MEAN_FORCE, FORCE_AMPLITUDE, STIFFNESS_MODULATION, FREQUENCY = 0, 1, 2, 3, 4


@kernel
def dead_zone(x):
    if x > 1.0:
        return x - 1.0
    if x < -1.0:
        return x + 1.0
    return 0.0


@kernel
def _restoring(x, mode):
    """g(x) continued smoothly from the frozen region ``mode`` (1: x > 1, 0: gap, -1: x < -1)."""
    if mode == 1:
        return x - 1.0
    if mode == -1:
        return x + 1.0
    return 0.0


@kernel
def _derivative(tau, x, v, mode, p):
    c = math.cos(p[FREQUENCY] * tau)
    a = (
        p[MEAN_FORCE]
        + p[FORCE_AMPLITUDE] * c
        - 2.0 * p[ZETA] * v
        - (1.0 + p[STIFFNESS_MODULATION] * c) * _restoring(x, mode)
    )
    return v, a


@kernel
def _rk4(tau, x, v, h, mode, p):
    k1x, k1v = _derivative(tau, x, v, mode, p)
    k2x, k2v = _derivative(tau + 0.5 * h, x + 0.5 * h * k1x, v + 0.5 * h * k1v, mode, p)
    k3x, k3v = _derivative(tau + 0.5 * h, x + 0.5 * h * k2x, v + 0.5 * h * k2v, mode, p)
    k4x, k4v = _derivative(tau + h, x + h * k3x, v + h * k3v, mode, p)
    return x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x), v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)


@kernel
def _region(x):
    return 1 if x > 1.0 else (-1 if x < -1.0 else 0)


@kernel
def integrate_clearance(x0, v0, tau0, dtau, n_steps, p, out):
    """RK4 with located edge crossings; ``out`` (n_steps + 1, 2) receives (x, v) per step."""
    x, v, tau = x0, v0, tau0
    mode = _region(x)
    out[0, 0], out[0, 1] = x, v
    for step in range(1, n_steps + 1):
        tau_end = tau0 + step * dtau
        for _ in range(16):
            h = tau_end - tau
            xn, vn = _rk4(tau, x, v, h, mode, p)
            new_mode = _region(xn)
            if new_mode == mode:
                break
            # first edge met when leaving ``mode`` towards ``new_mode``
            edge = 1.0 if mode == 1 else (-1.0 if mode == -1 else (1.0 if new_mode == 1 else -1.0))
            g_lo, g_hi = x - edge, xn - edge
            h_lo, h_hi = 0.0, h
            side = 0
            for _ in range(60):
                h_mid = (h_lo * g_hi - h_hi * g_lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (h_lo + h_hi)
                if not (h_lo < h_mid < h_hi):
                    h_mid = 0.5 * (h_lo + h_hi)
                xm, vm = _rk4(tau, x, v, h_mid, mode, p)
                if (xm - edge > 0.0) == (g_hi > 0.0) and xm != edge:
                    h_hi, g_hi = h_mid, xm - edge
                    if side == 1:
                        g_lo *= 0.5
                    side = 1
                else:
                    h_lo, g_lo = h_mid, xm - edge
                    if side == -1:
                        g_hi *= 0.5
                    side = -1
                if abs(g_hi) < 1e-14 or h_hi - h_lo < 1e-13 * h:
                    break
            x, v = _rk4(tau, x, v, h_hi, mode, p)
            tau += h_hi
            entered = _region(x)
            mode = entered if entered != mode else new_mode
            xn, vn = x, v
        x, v, tau = xn, vn, tau_end
        out[step, 0], out[step, 1] = x, v


def clearance_parameters(
    zeta: float, mean_force: float, force_amplitude: float, frequency: float, stiffness_modulation: float = 0.0
) -> np.ndarray:
    p = np.zeros(5)
    p[ZETA], p[MEAN_FORCE], p[FORCE_AMPLITUDE] = zeta, mean_force, force_amplitude
    p[STIFFNESS_MODULATION], p[FREQUENCY] = stiffness_modulation, frequency
    return p


def simulate_clearance(
    params: np.ndarray,
    periods: float,
    steps_per_period: int = 200,
    x0: float = None,
    v0: float = 0.0,
    tau0: float = 0.0,
    engine: str = "numba",
) -> tuple[np.ndarray, np.ndarray]:
    """(tau, states) over ``periods`` excitation periods 2 pi / Omega; x0 defaults to the
    static position 1 + F_m. ``engine``: ``'numba'`` or ``'python'`` (:mod:`nlrom.engine`)."""
    period = 2 * math.pi / params[FREQUENCY]
    n = int(round(periods * steps_per_period))
    out = np.empty((n + 1, 2))
    select(integrate_clearance, engine)(
        1.0 + params[MEAN_FORCE] if x0 is None else x0, v0, tau0, period / steps_per_period, n, params, out
    )
    return tau0 + np.arange(n + 1) * period / steps_per_period, out


def frequency_sweep(
    frequencies,
    zeta: float = 0.05,
    mean_force: float = 0.1,
    force_amplitude: float = 0.1,
    settle_periods: int = 80,
    measure_periods: int = 20,
    steps_per_period: int = 256,
    stiffness_modulation: float = 0.0,
    engine: str = "numba",
) -> dict:
    """Quasi-static frequency sweep of the clearance oscillator in the order given.

    At each Omega the run starts from the end state of the previous one (phase continued), so
    a sweep up and a sweep down follow different branches where several stable periodic
    motions coexist (the softening jump). After ``settle_periods`` the response is measured
    over ``measure_periods``: amplitude (max - min) / 2 of x, mean, extremes, the fraction
    of time in the gap and the Poincare spread max |x(t_k) - x(t_k - T)| (0 for period-1).
    ``engine``: ``'numba'`` or ``'python'`` (:mod:`nlrom.engine`)."""
    integrate = select(integrate_clearance, engine)
    x, v, tau, omega_prev = 1.0 + mean_force, 0.0, 0.0, 0.0
    rows = {k: [] for k in ("frequency", "amplitude", "mean", "maximum", "minimum", "gap_fraction", "poincare_spread")}
    for omega in frequencies:
        p = clearance_parameters(zeta, mean_force, force_amplitude, float(omega), stiffness_modulation)
        period = 2 * math.pi / omega
        # restart the phase at a multiple of the new period: same forcing phase as the old end
        phase = (omega_prev * tau) % (2 * math.pi)  # 0 at the first frequency (tau = 0)
        tau0 = phase / omega
        n = (settle_periods + measure_periods) * steps_per_period
        out = np.empty((n + 1, 2))
        integrate(x, v, tau0, period / steps_per_period, n, p, out)
        tail = out[settle_periods * steps_per_period :, 0]
        strobe = tail[::steps_per_period]
        rows["frequency"].append(float(omega))
        rows["amplitude"].append(0.5 * float(tail.max() - tail.min()))
        rows["mean"].append(float(tail.mean()))
        rows["maximum"].append(float(tail.max()))
        rows["minimum"].append(float(tail.min()))
        rows["gap_fraction"].append(float(np.mean(np.abs(tail) <= 1.0)))
        rows["poincare_spread"].append(float(np.max(np.abs(np.diff(strobe)))))
        x, v = out[-1]
        tau = tau0 + n * period / steps_per_period
        omega_prev = omega
    return {k: np.array(val) for k, val in rows.items()}
