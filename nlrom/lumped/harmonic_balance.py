"""Harmonic balance with arc-length continuation for the clearance oscillator (independent of
the time integrators; it is the reference of the frequency-sweep test).

Equation (Kahraman & Singh 1990, dimensionless; :mod:`nlrom.lumped.clearance`), theta = Omega tau:

    Omega^2 x_thth + 2 zeta Omega x_th + g(x) = F_m + F_a cos(theta),
    g(x) = x - 1 (x > 1), 0 (|x| <= 1), x + 1 (x < -1).

Periodic x(theta) = c_0 + sum_{n=1}^{H} (a_n cos n theta + b_n sin n theta). The nonlinear term is
projected by the alternating frequency-time scheme (Cameron & Griffin 1989): samples
x_j = E c on N equispaced theta_j, g_j = g(x_j), projection P = E^+ (exact discrete Fourier
coefficients for H < N / 2). Residual and Jacobian

    R(c, Omega) = (Omega^2 D^2 + 2 zeta Omega D) c + P g(E c) - f,
    dR/dc = Omega^2 D^2 + 2 zeta Omega D + P diag(g'(E c)) E,  dR/dOmega = (2 Omega D^2 + 2 zeta D) c,

D the d/dtheta operator on the coefficients (a_n -> n b_n, b_n -> -n a_n). g is continuous with
a jump in g', so the coefficients decay like n^-3 and H = 16 harmonics put the amplitude well
under 0.1 % of its converged value. The branch is followed through its folds by pseudo-arc-
length continuation (tangent predictor, Newton corrector on [R; t . (y - y_pred)] = 0).
Stability is not computed: a time integration picks the stable solutions, and the test
compares each with the nearest harmonic-balance solution at the same Omega.
"""

from __future__ import annotations

import math

import numpy as np


class ClearanceHarmonicBalance:
    """Residual and Jacobian of the clearance oscillator in H harmonics, N time samples."""

    def __init__(self, zeta: float, mean_force: float, force_amplitude: float, harmonics: int = 16, samples: int = 512):
        if samples <= 2 * harmonics:
            raise ValueError("need samples > 2 harmonics")
        self.zeta, self.mean_force, self.force_amplitude = zeta, mean_force, force_amplitude
        self.harmonics = harmonics
        theta = 2 * math.pi * np.arange(samples) / samples
        n = np.arange(1, harmonics + 1)
        self.theta = theta
        self.synthesis = np.hstack([np.ones((samples, 1)), np.cos(np.outer(theta, n)), np.sin(np.outer(theta, n))])
        weights = np.concatenate([[1.0 / samples], np.full(2 * harmonics, 2.0 / samples)])
        self.projection = self.synthesis.T * weights[:, None]
        size = 2 * harmonics + 1
        d = np.zeros((size, size))
        for k in range(1, harmonics + 1):
            d[k, harmonics + k] = k  # a_k of x' = k b_k
            d[harmonics + k, k] = -k  # b_k of x' = -k a_k
        self.derivative = d
        self.force = np.zeros(size)
        self.force[0], self.force[1] = mean_force, force_amplitude

    @property
    def size(self) -> int:
        return 2 * self.harmonics + 1

    def residual(self, c, omega):
        x = self.synthesis @ c
        g = np.where(x > 1, x - 1, np.where(x < -1, x + 1, 0.0))
        d = self.derivative
        return (omega**2 * d @ d + 2 * self.zeta * omega * d) @ c + self.projection @ g - self.force

    def jacobian(self, c, omega):
        x = self.synthesis @ c
        slope = (np.abs(x) > 1).astype(float)
        d = self.derivative
        jc = omega**2 * d @ d + 2 * self.zeta * omega * d + self.projection @ (slope[:, None] * self.synthesis)
        jw = (2 * omega * d @ d + 2 * self.zeta * d) @ c
        return jc, jw

    def solve(self, c, omega, tol=1e-12, iterations=50):
        """Newton at fixed Omega."""
        c = np.array(c, float)
        for _ in range(iterations):
            r = self.residual(c, omega)
            if np.linalg.norm(r) < tol:
                return c
            c = c - np.linalg.solve(self.jacobian(c, omega)[0], r)
        raise RuntimeError(f"harmonic balance did not converge at Omega = {omega}")

    def linear_guess(self, omega):
        """Response in permanent drive contact: x = 1 + F_m + F_a Re(e^{i theta} / (1 - W^2 + 2 i zeta W))."""
        c = np.zeros(self.size)
        h = 1.0 / complex(1 - omega**2, 2 * self.zeta * omega)
        c[0] = 1 + self.mean_force
        c[1], c[self.harmonics + 1] = self.force_amplitude * h.real, -self.force_amplitude * h.imag
        return c

    def amplitude(self, c):
        """(max - min) / 2 of x(theta) on a fine grid."""
        theta = np.linspace(0, 2 * math.pi, 2049)
        n = np.arange(1, self.harmonics + 1)
        x = (
            c[0]
            + np.cos(np.outer(theta, n)) @ c[1 : self.harmonics + 1]
            + np.sin(np.outer(theta, n)) @ c[self.harmonics + 1 :]
        )
        return 0.5 * float(x.max() - x.min())

    def branch(self, omega_start: float, omega_end: float, step: float = 0.01, max_points: int = 5000):
        """Pseudo-arc-length continuation from ``omega_start`` (permanent-contact guess) until
        Omega leaves [omega_start, omega_end]. Returns (omega, amplitude, coefficients)."""
        c = self.solve(self.linear_guess(omega_start), omega_start)
        y = np.concatenate([c, [omega_start]])
        tangent = np.zeros(self.size + 1)
        tangent[-1] = 1.0 if omega_end > omega_start else -1.0
        lo, hi = sorted((omega_start, omega_end))
        points = [y.copy()]
        for _ in range(max_points):
            jc, jw = self.jacobian(y[:-1], y[-1])
            a = np.hstack([jc, jw[:, None]])
            # new tangent: null vector of [jc jw], oriented like the old one
            t = np.linalg.solve(np.vstack([a, tangent]), np.concatenate([np.zeros(self.size), [1.0]]))
            t /= np.linalg.norm(t)
            tangent = t
            h = step
            for _attempt in range(8):
                guess = y + h * tangent
                z = guess.copy()
                ok = False
                for _it in range(30):
                    r = np.concatenate([self.residual(z[:-1], z[-1]), [tangent @ (z - guess)]])
                    if np.linalg.norm(r) < 1e-11:
                        ok = True
                        break
                    jc, jw = self.jacobian(z[:-1], z[-1])
                    m = np.vstack([np.hstack([jc, jw[:, None]]), tangent])
                    try:  # an iterate wholly in the gap has no restoring force: singular
                        z = z - np.linalg.solve(m, r)
                    except np.linalg.LinAlgError:
                        break
                if ok:
                    break
                h *= 0.5
            else:
                raise RuntimeError(f"continuation stalled at Omega = {y[-1]:.5f}")
            y = z
            points.append(y.copy())
            if not lo <= y[-1] <= hi:
                break
        coefficients = np.array(points)[:, :-1]
        omega = np.array(points)[:, -1]
        return omega, np.array([self.amplitude(c) for c in coefficients]), coefficients


def fold_frequencies(omega: np.ndarray) -> np.ndarray:
    """Omega at the turning points of a continued branch (sign changes of dOmega/ds)."""
    d = np.diff(omega)
    turns = np.nonzero(np.sign(d[1:]) != np.sign(d[:-1]))[0] + 1
    return omega[turns]


def amplitudes_at(omega_branch, amplitude_branch, omega: float) -> list[float]:
    """All branch amplitudes at ``omega`` (linear interpolation on every segment crossing it)."""
    out = []
    for i in range(len(omega_branch) - 1):
        w0, w1 = omega_branch[i], omega_branch[i + 1]
        if (w0 - omega) * (w1 - omega) <= 0 and w0 != w1:
            s = (omega - w0) / (w1 - w0)
            out.append(float(amplitude_branch[i] + s * (amplitude_branch[i + 1] - amplitude_branch[i])))
    return out


def solutions_at(balance: ClearanceHarmonicBalance, omega_branch, coefficients, omega: float) -> list[float]:
    """Amplitudes of every branch solution at exactly ``omega``: each segment of the continued
    branch that crosses ``omega`` seeds a fixed-Omega Newton solve."""
    out = []
    for i in range(len(omega_branch) - 1):
        w0, w1 = omega_branch[i], omega_branch[i + 1]
        if (w0 - omega) * (w1 - omega) <= 0 and w0 != w1:
            s = (omega - w0) / (w1 - w0)
            seed = coefficients[i] + s * (coefficients[i + 1] - coefficients[i])
            out.append(balance.amplitude(balance.solve(seed, omega)))
    return out
