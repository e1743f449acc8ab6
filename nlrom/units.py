"""Unit suffixes of case-file keys and their conversion to SI.

A case key ends in its unit (``module_mm``, ``torque_Nm``, ``speed_rpm``); the suffix is
looked up here once, in :mod:`nlrom.case.parse`, and the library sees SI values only (metres, radians,
pascals, kg/m3, rad/s, seconds, newtons).
"""

from __future__ import annotations

import math

#: suffix -> factor to SI. Longer suffixes are matched first.
SUFFIX_TO_SI: dict[str, float] = {
    "mm": 1e-3,
    "um": 1e-6,
    "m": 1.0,
    "deg": math.pi / 180.0,
    "rad": 1.0,
    "urad": 1e-6,
    "GPa": 1e9,
    "MPa": 1e6,
    "Pa": 1.0,
    "Nm": 1.0,
    "Nm_per_rad": 1.0,
    "N": 1.0,
    "rpm": 2.0 * math.pi / 60.0,
    "rad_s": 1.0,
    "rad_s2": 1.0,
    "s": 1.0,
    "per_s": 1.0,
    "Hz": 1.0,
    "kg": 1.0,
    "kg_m2": 1.0,
    "kg_m3": 1.0,
    "g_cm3": 1000.0,
    "N_per_m": 1.0,
    "N_per_mm": 1e3,
    "N_per_um": 1e6,
    "Ns_per_m": 1.0,
    "Ns_per_mm": 1e3,
}


def split_suffix(key: str) -> tuple[str, str | None]:
    """Split ``'face_width_mm'`` into ``('face_width', 'mm')``; no unit gives ``(key, None)``."""
    for suffix in sorted(SUFFIX_TO_SI, key=len, reverse=True):
        if key.endswith("_" + suffix):
            return key[: -len(suffix) - 1], suffix
    return key, None


def to_si(value: float, suffix: str | None) -> float:
    """Convert ``value`` given in ``suffix`` units to SI (no suffix: dimensionless)."""
    return value if suffix is None else value * SUFFIX_TO_SI[suffix]
