"""Torsional drive-line on the central nodes (``[driveline]``, docs/dynamics.md).

The pair's reduced coordinates are extended by the rotations of the motor and of the load,
each on a torsional shaft to its body's central rotation (FE sense):

    motor -- k_in -- pinion theta_p,        gear theta_g -- k_out -- load,

V = k_in (phi_m - theta_p)^2 / 2 + k_out (theta_g - phi_L)^2 / 2, T = J_m phi_m'^2 / 2 +
J_L phi_L'^2 / 2. Under the torque drive the motor is a free inertia that carries the drive
torque; under the speed drive the motor follows the manoeuvre exactly, so the input shaft is a
spring from the pinion's central rotation to the prescribed angle (its deviation is 0) and the
motor's inertia takes no part. The load always carries the brake torque.

Each shaft has a dashpot on its twist rate, c = 2 zeta_s sqrt(k J_1 J_2 / (J_1 + J_2)) (J_1, J_2
the rigid inertias of the ends it joins; J_2 infinite for the speed drive's prescribed motor):
the damping ratio zeta_s of the shaft with its two ends as an isolated two-inertia oscillator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nlrom.case import DrivelineSpec
from nlrom.errors import NlromInputError


@dataclass(frozen=True)
class Shaft:
    """A torsional shaft between coordinates ``ends`` (the second -1: to the prescribed motor)."""

    ends: tuple[int, int]
    stiffness: float  #: N m/rad
    damping: float  #: N m s/rad


@dataclass(frozen=True)
class DrivelineLayout:
    """Where the drive-line coordinates sit in the extended vector and what joins them."""

    size: int  #: coordinates in all, the pair's first
    motor: int | None  #: index of the motor's rotation (torque drive with an input shaft)
    load: int | None  #: index of the load's rotation
    shafts: tuple[Shaft, ...]

    def twist_rows(self, shapes: np.ndarray) -> np.ndarray:
        """(shafts, n) each shaft's twist in the coordinates of ``shapes`` (size, n): rows of
        phi_i - phi_j."""
        rows = np.zeros((len(self.shafts), shapes.shape[1]))
        for r, shaft in enumerate(self.shafts):
            i, j = shaft.ends
            rows[r] = shapes[i] - (shapes[j] if j >= 0 else 0.0)
        return rows

    @property
    def dashpots(self) -> np.ndarray:
        return np.array([s.damping for s in self.shafts])


def input_shaft_on_speed_drive(driveline: DrivelineSpec | None, torque_drive: bool) -> bool:
    """Whether the pinion's central rotation is a DoF under the speed drive: it is, on the input
    shaft to the prescribed motor."""
    return not torque_drive and driveline is not None and driveline.input_shaft_stiffness is not None


def extend(
    k: np.ndarray,
    m: np.ndarray,
    driveline: DrivelineSpec | None,
    *,
    pinion_theta: int | None,
    gear_theta: int,
    torque_drive: bool,
    pinion_inertia: float,
    gear_inertia: float,
) -> tuple[np.ndarray, np.ndarray, DrivelineLayout]:
    """K and M of the pair (coordinates [pair]) extended by the drive-line (module docstring),
    and the layout. ``pinion_theta`` / ``gear_theta``: the central rotations' indices
    (``pinion_theta`` None: held by the speed drive without an input shaft); ``pinion_inertia``,
    ``gear_inertia``: the bodies' rigid polar inertias (kg m^2), for the shaft dashpots."""
    n = k.shape[0]
    if driveline is None:
        return k, m, DrivelineLayout(n, None, None, ())
    zeta = driveline.shaft_damping_ratio
    extra: list[float] = []
    shafts: list[Shaft] = []
    motor = load = None
    if driveline.input_shaft_stiffness is not None:
        k_in = driveline.input_shaft_stiffness
        if pinion_theta is None:
            raise ValueError("an input shaft needs the pinion's central rotation")
        if torque_drive:
            if driveline.motor_inertia is None:
                raise NlromInputError(
                    "[driveline] input_shaft_stiffness_Nm_per_rad: under the torque drive the shaft needs the "
                    "motor it joins; allowed: motor_inertia_kg_m2 > 0 with it, or [dynamics] pinion_drive = "
                    "'speed' (the motor follows the manoeuvre)"
                )
            motor = n + len(extra)
            extra.append(driveline.motor_inertia)
            shafts.append(
                Shaft((motor, pinion_theta), k_in, _dashpot(zeta, k_in, driveline.motor_inertia, pinion_inertia))
            )
        else:
            shafts.append(Shaft((pinion_theta, -1), k_in, _dashpot(zeta, k_in, pinion_inertia, math.inf)))
    if driveline.output_shaft_stiffness is not None:
        if driveline.load_inertia is None:
            raise NlromInputError(
                "[driveline] output_shaft_stiffness_Nm_per_rad: the shaft needs the load it joins; allowed: "
                "load_inertia_kg_m2 > 0 with it"
            )
        k_out = driveline.output_shaft_stiffness
        load = n + len(extra)
        extra.append(driveline.load_inertia)
        shafts.append(Shaft((gear_theta, load), k_out, _dashpot(zeta, k_out, gear_inertia, driveline.load_inertia)))
    size = n + len(extra)
    stiffness, mass = np.zeros((size, size)), np.zeros((size, size))
    stiffness[:n, :n], mass[:n, :n] = k, m
    for j, inertia in enumerate(extra):
        mass[n + j, n + j] = inertia
    for shaft in shafts:
        i, j = shaft.ends
        stiffness[i, i] += shaft.stiffness
        if j >= 0:
            stiffness[j, j] += shaft.stiffness
            stiffness[i, j] -= shaft.stiffness
            stiffness[j, i] -= shaft.stiffness
    return stiffness, mass, DrivelineLayout(size, motor, load, tuple(shafts))


def _dashpot(zeta: float, stiffness: float, first: float, second: float) -> float:
    """c = 2 zeta sqrt(k J_1 J_2 / (J_1 + J_2)) (J_2 infinite: 2 zeta sqrt(k J_1))."""
    reduced = first if math.isinf(second) else first * second / (first + second)
    return 2 * zeta * math.sqrt(stiffness * reduced)
