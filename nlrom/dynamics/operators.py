"""Per-position operators of the coupled NL-ROM for the stepper, at one run torque.

Boundary conditions (docs/dynamics.md): the pinion hub follows the manoeuvre's angle exactly
(speed-controlled motor: its central rotation theta_p is removed), the gear is braked by the
constant torque T_g = T_p r_bg / r_bp at its central node and is free otherwise. The only rigid
mode of the pair is thereby removed: the gear is held by the tooth contacts alone, and when all
contacts open it turns freely until the next impact, so nothing drifts. The coordinates are
deviations from the rigid kinematic motion; the manoeuvre's angular acceleration enters as the
d'Alembert loads of the two bodies' rigid rotations (centrifugal and gyroscopic terms neglected).

Coupled coordinates per position: [pinion q without theta_p, gear q]. Contact slot s joins the
pinion and gear slot coordinates with b_s = e_p,s + e_g,s; its compression is
delta_s = -(b_s^T q) - e_s (e_s = 0 drive, j_bt coast: coast flanks stand open by the backlash).
Each position's (K, M) of both bodies is diagonalised once, q = Phi eta, Phi^T M Phi = I, so
the Newmark matrix is diagonal for every time step plus the rank-|A| contact update.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from nlrom.contact.local import local_approach
from nlrom.reduction.rom import CoupledROM


@dataclass(frozen=True)
class StepperOperators:
    """Arrays the stepper reads, one row per mesh position (modal coordinates)."""

    eigenvalues: np.ndarray  #: (N, n) omega^2
    modal_damping: np.ndarray  #: (N, n) Rayleigh a + b omega^2
    slot_vectors: np.ndarray  #: (N, n, S2) U = Phi^T b
    slot_stiffness: np.ndarray  #: (N, S2) contact spring, 0 for empty slots
    slot_damping: np.ndarray  #: (N, S2) mesh dashpot
    slot_gap: np.ndarray  #: (S2,) initial separation e_s
    slot_exists: np.ndarray  #: (N, S2) bool
    brake: np.ndarray  #: (N, n) Phi^T f of the gear brake torque, per N m
    inertia_pinion: np.ndarray  #: (N, n) Phi^T (-M r_p), per rad/s^2 of the pinion
    inertia_gear: np.ndarray  #: (N, n) Phi^T (+M r_g), per rad/s^2 of the gear (pair sense)
    transfer: np.ndarray  #: (N, n, n) modal velocity transfer position z -> z + 1
    transfer_displacement: np.ndarray  #: (N, n, n) modal displacement transfer
    dte_row: np.ndarray  #: (N, n) DTE = dte_row . eta
    mode_shapes: np.ndarray  #: (N, n, n) Phi (physical reduced coordinates)
    gear_ratio: float
    torque: float
    ste: np.ndarray  #: (N,) LTCA STE at the run torque (drive)

    @property
    def positions(self) -> int:
        return self.eigenvalues.shape[0]

    @property
    def slots(self) -> int:
        return self.slot_stiffness.shape[1]


def _interpolate_in_torque(table: np.ndarray, torques: np.ndarray, torque: float) -> np.ndarray:
    """Linear interpolation along the first axis (clamped outside the tabulated torques)."""
    if len(torques) == 1:
        return table[0]
    k = int(np.clip(np.searchsorted(torques, torque) - 1, 0, len(torques) - 2))
    w = np.clip((torque - torques[k]) / (torques[k + 1] - torques[k]), 0.0, 1.0)
    return (1 - w) * table[k] + w * table[k + 1]


def slot_secant_stiffness(rom: CoupledROM, torque: float) -> np.ndarray:
    """(N, 2, S) secant stiffness F / delta_c of each slot's local contact law at its static
    load (mean pair load T / (r_b1 eps) where the slot carries none, e.g. the coast flanks)."""
    load = _interpolate_in_torque(rom.slot_load, rom.torques, torque)
    exists = np.isfinite(rom.slot_roll)
    pairs_per_position = np.maximum(exists[:, 0].sum(axis=1), 1)
    mean_load = torque / rom.base_radius_pinion / pairs_per_position.mean()
    load = np.where(load > 0, load, mean_load)
    radius = np.where(exists, rom.slot_reduced_radius, 1.0)
    approach, _ = local_approach(load / rom.face_width, radius, rom.strip_half_width, rom.youngs_modulus,
                                 rom.poisson_ratio)
    return np.where(exists, load / approach, 0.0)


def stepper_operators(rom: CoupledROM, torque: float, rayleigh: tuple[float, float] = (0.0, 0.0),
                      mesh_damping_ratio: float = 0.0) -> StepperOperators:
    """Modal operators of every position for a run at pinion torque ``torque`` (N m).

    ``rayleigh`` = (a, b): body damping C = a M + b K; ``mesh_damping_ratio`` zeta_m: a dashpot
    c_s = 2 zeta_m sqrt(k_s m_s) on each contact, m_s = 1 / (b_s^T M^-1 b_s) its reduced mass."""
    p, g = rom.pinion, rom.gear
    n_p = p.size - 1
    n = n_p + g.size
    positions, _, per_flank = rom.slot_roll.shape
    s2 = 2 * per_flank
    stiffness = slot_secant_stiffness(rom, torque).reshape(positions, s2)
    exists = np.isfinite(rom.slot_roll).reshape(positions, s2)
    ratio = rom.base_radius_gear / rom.base_radius_pinion
    out = {k: np.zeros((positions, n)) for k in ("eigenvalues", "modal_damping", "brake", "inertia_pinion",
                                                  "inertia_gear", "dte_row")}
    vectors = np.zeros((positions, n, s2))
    shapes = np.zeros((positions, n, n))
    damping = np.zeros((positions, s2))
    physical_transfer = np.zeros((positions, n, n))
    physical_displacement = np.zeros((positions, n, n))
    masses = []
    for z in range(positions):
        k = scipy.linalg.block_diag(p.stiffness[z, 1:, 1:], g.stiffness[z])
        m = scipy.linalg.block_diag(p.mass[z, 1:, 1:], g.mass[z])
        values, phi = scipy.linalg.eigh(k, m)
        shapes[z] = phi
        masses.append(m)
        out["eigenvalues"][z] = np.clip(values, 0.0, None)
        out["modal_damping"][z] = rayleigh[0] + rayleigh[1] * out["eigenvalues"][z]
        b = np.zeros((n, s2))
        for f in range(2):
            for s in range(per_flank):
                i, j = p.interface[z, f, s], g.interface[z, f, s]
                if i >= 0:
                    b[i - 1, f * per_flank + s] = 1.0
                    b[n_p + j, f * per_flank + s] = 1.0
        vectors[z] = phi.T @ b
        reduced_mass = np.where(exists[z], 1.0 / np.maximum((vectors[z] ** 2).sum(axis=0), 1e-300), 0.0)
        damping[z] = 2 * mesh_damping_ratio * np.sqrt(stiffness[z] * reduced_mass)
        force = np.zeros(n)
        force[n_p] = 1.0  # brake torque on the gear's FE theta (counter-clockwise: against the drive)
        out["brake"][z] = phi.T @ force
        rigid_p = np.concatenate([p.rigid_coordinates[z, 1:], np.zeros(g.size)])
        rigid_g = np.concatenate([np.zeros(n_p), g.rigid_coordinates[z]])
        out["inertia_pinion"][z] = phi.T @ (-(m @ rigid_p))
        out["inertia_gear"][z] = phi.T @ (m @ rigid_g)  # gear accelerates clockwise = -FE theta
        out["dte_row"][z] = rom.base_radius_gear * phi[n_p]  # DTE = r_bg theta_g (FE sense)
        physical_transfer[z] = scipy.linalg.block_diag(p.transfer[z, 1:, 1:], g.transfer[z])
        physical_displacement[z] = scipy.linalg.block_diag(p.transfer_displacement[z, 1:, 1:], g.transfer_displacement[z])
    transfer = np.zeros((positions, n, n))
    transfer_displacement = np.zeros((positions, n, n))
    for z in range(positions):
        nxt = (z + 1) % positions
        transfer[z] = shapes[nxt].T @ masses[nxt] @ physical_transfer[z] @ shapes[z]
        transfer_displacement[z] = shapes[nxt].T @ masses[nxt] @ physical_displacement[z] @ shapes[z]
    gap = np.concatenate([np.zeros(per_flank), np.full(per_flank, rom.backlash_line_of_action)])
    ste = _interpolate_in_torque(rom.ste[:, :, 0], rom.torques, torque)
    return StepperOperators(
        eigenvalues=out["eigenvalues"], modal_damping=out["modal_damping"], slot_vectors=vectors,
        slot_stiffness=stiffness, slot_damping=damping, slot_gap=gap, slot_exists=exists, brake=out["brake"],
        inertia_pinion=out["inertia_pinion"], inertia_gear=out["inertia_gear"], transfer=transfer,
        transfer_displacement=transfer_displacement,
        dte_row=out["dte_row"], mode_shapes=shapes, gear_ratio=ratio, torque=torque, ste=ste)


def gear_brake_torque(operators: StepperOperators) -> float:
    """T_g = T_p r_bg / r_bp: the brake that balances the pinion torque through the mesh."""
    return operators.torque * operators.gear_ratio
