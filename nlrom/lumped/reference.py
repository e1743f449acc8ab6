"""Independent reference for the lumped kernels: the full 6-DOF system by scipy ``solve_ivp``.

Unlike the kernels (5 vibratory coordinates, relative torsion x), this integrates all six
vibratory coordinates q = [y_p, z_p, theta_p, y_g, z_g, theta_g] (rotations measured from the
prescribed rigid rotation) in matrix form

    M q'' = f - C_b q' - K_b q - a F,   F = k(phi) f(a.q) + c_m a.q'   (0 in the gap)

with a = d lambda / d q, the motor torque T_p = T_g R_p/R_g + (I_p + I_g R_p^2/R_g^2) alpha and
the gear load T_g = T_p,static R_g / R_p, and the mesh stiffness summed directly from its
Fourier series. The contact mode is frozen between events; ``solve_ivp`` locates lambda = +-b
as terminal events and the integration restarts in the new mode. It therefore checks the
reduction to the relative coordinate, the force law and the event handling of the kernels.
"""

from __future__ import annotations


import numpy as np

from nlrom.lumped.model import HelicalPairModel


def to_full_state(model: HelicalPairModel, state: np.ndarray) -> np.ndarray:
    """10-state [y_p, z_p, y_g, z_g, x, velocities] -> 12-state [q, q'] (zero rigid part)."""
    state = np.asarray(state, float)
    full = np.zeros(12)
    for offset_full, offset in ((0, 0), (6, 5)):
        th_p, th_g = model.rotations(state[offset + 4])
        full[offset_full : offset_full + 6] = (
            state[offset],
            state[offset + 1],
            th_p,
            state[offset + 2],
            state[offset + 3],
            th_g,
        )
    return full


def solve_ivp_reference(
    model: HelicalPairModel,
    duration: float,
    state0: np.ndarray,
    t_eval: np.ndarray,
    speed_start: float = 0.0,
    acceleration: float = 0.0,
    rtol: float = 1e-9,
    method: str = "DOP853",
    max_step: float = np.inf,
) -> tuple[np.ndarray, list]:
    """lambda(t_eval) and the times of the gap-edge events, by ``solve_ivp`` with restarts."""
    from scipy.integrate import solve_ivp

    mass, _, _ = model.matrices_6dof(0.0)
    k_b = np.diag(
        [
            model.pinion_radial_stiffness,
            model.pinion_axial_stiffness,
            0.0,
            model.gear_radial_stiffness,
            model.gear_axial_stiffness,
            0.0,
        ]
    )
    c_py, c_pz, c_gy, c_gz = model.bearing_damping()
    c_b = np.diag([c_py, c_pz, 0.0, c_gy, c_gz, 0.0])
    a = model.mesh_vector()
    inverse_mass = 1.0 / np.diag(mass)
    r_p, r_g = model.pinion_base_radius, model.gear_base_radius
    gear_torque = model.pinion_torque * r_g / r_p
    motor_torque = (
        gear_torque * r_p / r_g + (model.pinion_inertia + model.gear_inertia * (r_p / r_g) ** 2) * acceleration
    )
    # rotations are measured from the rigid rotation, which has accelerations alpha, alpha R_p/R_g
    external = np.zeros(6)
    external[2] = motor_torque - model.pinion_inertia * acceleration
    external[5] = -gear_torque - model.gear_inertia * acceleration * r_p / r_g
    b, c_m = model.half_backlash, model.mesh_damping

    def phase(t):
        return model.pinion_teeth * (speed_start * t + 0.5 * acceleration * t * t)

    def make_rhs(mode):
        stiffness = model.drive_stiffness if mode == 1 else model.back_stiffness

        def rhs(t, y):
            q, v = y[:6], y[6:]
            if mode == 0:
                force = 0.0
            else:
                k = float(stiffness.evaluate(phase(t)))
                force = k * (a @ q - mode * b) + c_m * (a @ v)
            return np.concatenate([v, inverse_mass * (external - c_b @ v - k_b @ q - a * force)])

        return rhs

    def mode_of(lam):
        return 1 if lam > b else (-1 if lam < -b else 0)

    def edge_event(value, direction):
        def event(t, y):
            return a @ y[:6] - value

        event.terminal, event.direction = True, direction
        return event

    y = to_full_state(model, state0)
    t, mode, events = 0.0, mode_of(a @ y[:6]), []
    out = np.full(len(t_eval), np.nan)
    scale = np.concatenate([np.full(6, 1e-12), np.full(6, 1e-9)])
    scale[[2, 8]] /= r_p
    scale[[5, 11]] /= r_g
    while t < duration:
        if mode == 1:
            event_list = [edge_event(b, -1)]
        elif mode == -1:
            event_list = [edge_event(-b, 1)]
        else:
            event_list = [edge_event(b, 1), edge_event(-b, -1)]
        inside = (t_eval >= t) & (t_eval <= duration)
        sol = solve_ivp(
            make_rhs(mode),
            (t, duration),
            y,
            method=method,
            rtol=rtol,
            atol=scale * rtol,
            t_eval=t_eval[inside],
            events=event_list,
            max_step=max_step,
        )
        if np.size(sol.t):
            out[np.flatnonzero(inside)[: sol.t.size]] = a @ sol.y[:6]
        if sol.status != 1:
            break
        hit = next(i for i, te in enumerate(sol.t_events) if te.size)
        t, y = float(sol.t_events[hit][0]), sol.y_events[hit][0]
        if mode == 0:
            mode = 1 if event_list[hit].direction > 0 else -1
        else:
            mode = 0 if b > 0 else -mode
        events.append(t)
    return out, events
