"""Involute function, its inverse, and the invariant of a family of involute flanks."""

from __future__ import annotations

import numpy as np


def involute(alpha):
    """inv(alpha) = tan(alpha) - alpha."""
    return np.tan(alpha) - alpha


def inverse_involute(value, tol: float = 1e-15):
    """alpha with inv(alpha) = value (Newton on tan(a) - a, started from Cheng's estimate)."""
    value = np.asarray(value, dtype=float)
    alpha = np.cbrt(3.0 * value) * (1.0 - 0.2 * np.cbrt(3.0 * value) ** 2)
    alpha = np.clip(alpha, 1e-8, 1.5)
    for _ in range(50):
        step = (np.tan(alpha) - alpha - value) / np.tan(alpha) ** 2
        alpha = alpha - step
        if np.all(np.abs(step) < tol):
            break
    return alpha if alpha.ndim else float(alpha)


def pressure_angle_at(base_radius: float, radius):
    """Transverse pressure angle of the involute at ``radius``: cos(alpha) = r_b / r."""
    return np.arccos(np.clip(base_radius / np.asarray(radius, dtype=float), -1.0, 1.0))


def flank_invariant(x, y, base_radius: float):
    """I(P) = psi + inv(alpha), cos(alpha) = r_b / |P|, of a point P = (x, y) with polar angle
    psi: constant along each involute of the base circle unwound counter-clockwise (the polar
    angle of its start on the base circle), so the involutes through two points are r_b (I_2 -
    I_1) apart along their common normals, the base-circle tangents (points inside the base
    circle get alpha = 0)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return np.arctan2(y, x) + involute(pressure_angle_at(base_radius, np.hypot(x, y)))
