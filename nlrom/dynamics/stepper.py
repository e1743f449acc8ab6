"""Newmark stepper of the NL-ROM (numba), one fixed angular increment per step.

Average acceleration Newmark (beta = 1/4, gamma = 1/2; Newmark 1959, seed 004 eq. 3) in the
modal coordinates eta of the current mesh position (:mod:`nlrom.dynamics.operators`): with the
predictors u* = u + dt v + (1/2 - beta) dt^2 a and v* = v + (1 - gamma) dt a, the accelerations
at the end of the step solve

    [D + sum_{s in A} w_s U_s U_s^T] a = f - c o v* - lambda o u* - sum_{s in A} U_s (k_s U_s.u* + c_s U_s.v* + k_s e_s),
    D = 1 + gamma dt c + beta dt^2 lambda (diagonal),   w_s = beta dt^2 k_s + gamma dt c_s,

A the closed contacts. The diagonal part is inverted for any dt by a division and the contact
part (rank |A| <= 2 S) by the Woodbury identity, so no matrix is refactorised per step. One
step of iterative refinement on the Woodbury residual keeps the round-off at the level of a
direct solve (modal stiffnesses span 13 decades): energy is conserved to 1e-10 over 1e5 steps.

Contact loss (seed 004 Fig. 2): a closed contact whose spring turns tensile (delta_s < 0) is
opened and the step repeated until only compressed springs remain; the mesh dashpot acts while
the contact is closed (as the lumped models switch it off in the gap), so a contact separating
fast may carry a small tensile damping force in the step in which it opens. (Opening on the
total force left compressed springs open for the next step to close again with 1/2 k delta^2.) Vibro-impact
(seed 004 eq. 5, generalised): an open contact that closes during the step gets the impulse
J = (1 + e) v^- / (U_s . U_s) along U_s (U_s . U_s = b^T M^-1 b = 1/m_p + 1/m_g), which turns
its approach velocity v^- into -e v^- and keeps the momentum of the two bodies; the penetration
reached within the step is removed along the same direction (u += delta U_s / (U_s . U_s), the
smallest correction in the mass norm), so the contact spring, active from the next step on,
starts unloaded instead of with 1/2 k delta^2 of energy that no impact supplied. Then displacements and velocities move to the next position's
basis by the modal transfer (the last one of the mesh cycle re-indexes the teeth) and the
accelerations are recomputed from the equation of motion there (a projected acceleration is
not consistent with the new position's operators and feeds a growing error through the
Newmark predictor).

``run_steps`` is compiled with numba; ``run_steps.py_func`` with ``dense=True`` is its plain
numpy twin that assembles and solves the full Newmark matrix every step (tests, benchmark).
"""
from __future__ import annotations

import numpy as np
from numba import njit

BETA, GAMMA = 0.25, 0.5


@njit(cache=True)
def run_steps(positions, dt, alpha_pinion, eigenvalues, modal_damping, slot_vectors, slot_stiffness,
              slot_damping, slot_gap, slot_exists, brake, inertia_pinion, inertia_gear, transfer,
              transfer_displacement, dte_row,
              brake_torque, gear_ratio, restitution, advance, unilateral, dense,
              u, v, a, active, out_dte, out_force, out_closed, out_impacts):
    """Advance ``len(dt)`` steps in place (state u, v, a, active); write per-step DTE, slot
    forces, closed flags and impact counts. Returns the number of steps with contact loss on
    a drive slot."""
    n = u.shape[0]
    s2 = slot_stiffness.shape[1]
    half = s2 // 2
    loss_steps = 0
    removed = np.zeros(s2, dtype=np.bool_)
    idx_buffer = np.zeros(s2, dtype=np.int64)
    u_star = np.empty(n)
    v_star = np.empty(n)
    for i in range(dt.shape[0]):
        z = positions[i]
        h = dt[i]
        for k in range(n):
            u_star[k] = u[k] + h * v[k] + (0.5 - BETA) * h * h * a[k]
            v_star[k] = v[k] + (1.0 - GAMMA) * h * a[k]
        base = (brake_torque * brake[z] + alpha_pinion[i] * inertia_pinion[z]
                + (alpha_pinion[i] / gear_ratio) * inertia_gear[z]
                - modal_damping[z] * v_star - eigenvalues[z] * u_star)
        diag = 1.0 + GAMMA * h * modal_damping[z] + BETA * h * h * eigenvalues[z]
        removed[:] = False
        force = np.zeros(s2)
        for _ in range(2 * s2 + 2):
            m = 0
            for s in range(s2):
                if active[s] and slot_exists[z, s]:
                    idx_buffer[m] = s
                    m += 1
            idx = idx_buffer[:m]
            rhs = base.copy()
            w = np.empty(m)
            basis = np.empty((n, m))
            for j in range(m):
                s = idx[j]
                us = slot_vectors[z, :, s]
                basis[:, j] = us
                w[j] = BETA * h * h * slot_stiffness[z, s] + GAMMA * h * slot_damping[z, s]
                rhs -= us * (slot_stiffness[z, s] * (us @ u_star) + slot_damping[z, s] * (us @ v_star)
                             + slot_stiffness[z, s] * slot_gap[s])
            if dense:
                matrix = np.diag(diag)
                for j in range(m):
                    matrix += w[j] * np.outer(basis[:, j], basis[:, j])
                acc = np.linalg.solve(matrix, rhs)
            else:
                y = rhs / diag
                if m > 0:
                    scaled = basis / diag.reshape(n, 1)
                    small = basis.T @ scaled
                    for j in range(m):
                        small[j, j] += 1.0 / w[j]
                    acc = y - scaled @ np.linalg.solve(small, basis.T @ y)
                    # one step of iterative refinement: the Woodbury residual, solved the same way
                    residual = rhs - diag * acc - basis @ (w * (basis.T @ acc))
                    y = residual / diag
                    acc += y - scaled @ np.linalg.solve(small, basis.T @ y)
                else:
                    acc = y
            for k in range(n):
                u[k] = u_star[k] + BETA * h * h * acc[k]
                v[k] = v_star[k] + GAMMA * h * acc[k]
                a[k] = acc[k]
            worst, worst_delta = -1, 0.0
            for j in range(m):
                s = idx[j]
                us = slot_vectors[z, :, s]
                delta = -(us @ u) - slot_gap[s]
                force[s] = slot_stiffness[z, s] * delta - slot_damping[z, s] * (us @ v)
                if unilateral and delta < worst_delta:
                    worst, worst_delta = s, delta
            if worst < 0:
                break
            active[worst] = False  # tension: open the contact and repeat the step
            removed[worst] = True
            force[worst] = 0.0
        impacts = 0
        lost = False
        for s in range(s2):
            if not slot_exists[z, s]:
                out_force[i, s], out_closed[i, s] = 0.0, False
                continue
            if unilateral and not active[s]:
                force[s] = 0.0
                us = slot_vectors[z, :, s]
                delta = -(us @ u) - slot_gap[s]
                approach = -(us @ v)
                if delta > 0.0 and not removed[s] and approach > 0.0:
                    weight = us @ us
                    impulse = (1.0 + restitution) * approach / weight
                    v += impulse * us
                    u += (delta / weight) * us  # back onto the contact: the spring starts unloaded
                    impacts += 1
                    active[s] = True
                elif s < half:
                    lost = True
            out_force[i, s] = force[s]
            out_closed[i, s] = active[s]
        out_impacts[i] = impacts
        out_dte[i] = dte_row[z] @ u
        if lost:
            loss_steps += 1
        if advance:
            nxt = positions[i + 1] if i + 1 < positions.shape[0] else (z + 1) % eigenvalues.shape[0]
            u[:] = transfer_displacement[z] @ u
            v[:] = transfer[z] @ v
            for s in range(s2):  # next position's slots: closed where they compress
                if not unilateral:
                    active[s] = slot_exists[nxt, s]
                elif slot_exists[nxt, s]:
                    active[s] = (-(slot_vectors[nxt, :, s] @ u) - slot_gap[s]) >= 0.0
                else:
                    active[s] = False
            a[:] = transfer[z] @ a
    return loss_steps


def modal_energy(eigenvalues, slot_vectors, slot_stiffness, u, v) -> float:
    """Kinetic plus strain energy of the linear coupled system (all contacts as springs)."""
    contact = slot_vectors.T @ u
    return float(0.5 * v @ v + 0.5 * (eigenvalues * u) @ u + 0.5 * (slot_stiffness * contact) @ contact)

