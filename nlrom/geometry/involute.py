"""Involute function and its inverse."""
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
