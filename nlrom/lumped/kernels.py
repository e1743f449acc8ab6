"""Compiled kernels of the 6-DOF helical pair: right-hand side and an event-aware fixed-step RK4.

Plain arrays and scalars only. Each is a :func:`nlrom.engine.kernel`; ``engine="python"`` of
:func:`nlrom.lumped.model.simulate` runs their plain Python twins, which the tests hold against
the compiled kernels to round-off.

State (10): ``[y_p, z_p, y_g, z_g, x, dy_p, dz_p, dy_g, dz_g, dx]`` with
x = R_p theta_p - R_g theta_g the relative torsional displacement (m) of the two vibratory
rotations (the rigid-body rotation is removed, see :mod:`nlrom.lumped.model`).

Equations ([Backside-6DOF] and [Du2020], re-derived in :mod:`nlrom.lumped.model`)::

    lambda = cos(beta_b) (y_p - y_g + x) + sin(beta_b) (z_p - z_g)
    F      = k1(phi) (lambda - b) + c_m dlambda     lambda >  b   (mode +1, drive flank)
           = 0                                      |lambda| <= b (mode 0, gap)
           = k2(phi) (lambda + b) + c_m dlambda     lambda < -b   (mode -1, back flank)
    m_p y_p'' + c_py y_p' + k_py y_p = -cos(beta_b) F     m_g y_g'' + ... = +cos(beta_b) F
    m_p z_p'' + c_pz z_p' + k_pz z_p = -sin(beta_b) F     m_g z_g'' + ... = +sin(beta_b) F
    m_e x'' = F_load - cos(beta_b) F
    phi(t) = phi_0 + z_p (Omega_0 t + alpha t^2 / 2)

plus, with the mesh-in impact on, the transverse pulse F_s(t) added to cos(beta_b) F in the
y and x equations (:mod:`nlrom.lumped.impact`); with a static transmission error e(phi) the
spring feels lambda - e (gap edges on lambda - e = +-b); with tooth friction the x equation
gets - F sum_j share_j mu_j eta_j (g_p s_p,j + g_g s_g,j) in drive contact
(:mod:`nlrom.lumped.friction`).

Nonsmoothness: each RK4 step integrates with the contact mode frozen (a smooth field, so the
step keeps its order). When the end of a step lies across a gap edge lambda = +-b, the crossing
time is found by Illinois regula falsi on the step length (each trial is a full RK4 step from
the step's start), the state is advanced to just across the edge, the mode switched, and the
rest of the step integrated in the new mode, so the output grid stays uniform. A crossing and
return inside one step (grazing) is not seen; the step must resolve the motion.
"""

import math

import numpy as np

from nlrom.bracketing import illinois_step
from nlrom.engine import kernel


# parameter vector layout
MASS_PINION, MASS_GEAR, EQUIVALENT_MASS = 0, 1, 2
KY_PINION, KZ_PINION, KY_GEAR, KZ_GEAR = 3, 4, 5, 6
CY_PINION, CZ_PINION, CY_GEAR, CZ_GEAR = 7, 8, 9, 10
COS_BETA, SIN_BETA, MESH_DAMPING, HALF_BACKLASH, LOAD_FORCE = 11, 12, 13, 14, 15
PINION_TEETH, SPEED_START, ACCELERATION, PHASE_START = 16, 17, 18, 19
IMPACT_FORCE_PER_SPEED, IMPACT_FRACTION = 20, 21
STE_AMPLITUDE = 22
FRICTION_SCALE, CONTACT_RATIO, PATH_START, BASE_PITCH, LOA_LENGTH = 23, 24, 25, 26, 27
PINION_ARM_FACTOR, GEAR_ARM_FACTOR, SPEED_RATIO = 28, 29, 30
PARAMETER_COUNT = 31
STATE_SIZE = 10

DRIVE, GAP, BACK = 1, 0, -1


@kernel
def mesh_phase(t, params):
    """phi(t) = phi_0 + z_p (Omega_0 t + alpha t^2 / 2): exact integral of the mesh frequency."""
    return params[PHASE_START] + params[PINION_TEETH] * (params[SPEED_START] * t + 0.5 * params[ACCELERATION] * t * t)


@kernel
def fourier_stiffness(row, phase):
    """k = row[0] + sum_n row[n] cos(n phi) + row[N + n] sin(n phi) (angle-addition recurrence)."""
    harmonics = (row.shape[0] - 1) // 2
    c1, s1 = math.cos(phase), math.sin(phase)
    cn, sn = c1, s1
    value = row[0]
    for n in range(harmonics):
        value += row[1 + n] * cn + row[1 + harmonics + n] * sn
        cn, sn = cn * c1 - sn * s1, sn * c1 + cn * s1
    return value


@kernel
def transmission_error(state, params):
    """lambda = cos(beta_b) (y_p - y_g + x) + sin(beta_b) (z_p - z_g)."""
    return params[COS_BETA] * (state[0] - state[2] + state[4]) + params[SIN_BETA] * (state[1] - state[3])


@kernel
def mesh_cycle_fraction(t, params):
    """tau = frac(phi / 2 pi): where in the mesh cycle the pair that entered last is."""
    cycles = mesh_phase(t, params) / (2.0 * math.pi)
    return cycles - math.floor(cycles)


@kernel
def static_error(t, params):
    """STE excitation e(phi) = e_a cos(phi) along the tooth normal ([Friction-5DOF]'s f_aT b)."""
    if params[STE_AMPLITUDE] == 0.0:
        return 0.0
    return params[STE_AMPLITUDE] * math.cos(mesh_phase(t, params))


@kernel
def static_error_rate(t, params):
    """de/dt = -e_a sin(phi) z_p Omega_p(t)."""
    if params[STE_AMPLITUDE] == 0.0:
        return 0.0
    speed = params[SPEED_START] + params[ACCELERATION] * t
    return -params[STE_AMPLITUDE] * math.sin(mesh_phase(t, params)) * params[PINION_TEETH] * speed


@kernel
def mesh_deflection(t, state, params):
    """lambda - e(t): the deflection the mesh spring feels (gap edges at +-b)."""
    return transmission_error(state, params) - static_error(t, params)


@kernel
def buckingham_friction(speed):
    """mu(V) = 0.05 exp(-3.175 |V|) + 0.01 sqrt(|V|), V the sliding speed in m/s ([Friction-5DOF])."""
    v = abs(speed)
    return 0.05 * math.exp(-3.175 * v) + 0.01 * math.sqrt(v)


@kernel
def friction_factor(t, params):
    """sum over the pairs in contact of share_j mu_j eta_j (g_p s_p,j + g_g s_g,j): the
    friction generalised force on x per unit normal force (:mod:`nlrom.lumped.friction`)."""
    scale = params[FRICTION_SCALE]
    if scale == 0.0:
        return 0.0
    tau = mesh_cycle_fraction(t, params)
    ratio = params[CONTACT_RATIO]
    pairs = 0
    for j in range(4):
        if tau + j < ratio:
            pairs += 1
    speed = params[SPEED_START] + params[ACCELERATION] * t
    total = 0.0
    for j in range(pairs):
        s_p = params[PATH_START] + params[BASE_PITCH] * (tau + j)
        s_g = params[LOA_LENGTH] - s_p
        sliding = speed * (s_p - params[SPEED_RATIO] * s_g)
        eta = 1.0 if sliding > 0.0 else (-1.0 if sliding < 0.0 else 0.0)
        total += buckingham_friction(sliding) * eta * (params[PINION_ARM_FACTOR] * s_p + params[GEAR_ARM_FACTOR] * s_g)
    return scale * total / pairs


@kernel
def contact_mode(lam, half_backlash):
    if lam > half_backlash:
        return DRIVE
    if lam < -half_backlash:
        return BACK
    return GAP


@kernel
def mesh_force(t, state, mode, params, stiffness):
    """Normal mesh force F of the frozen contact ``mode`` ([Backside-6DOF] backlash function)."""
    if mode == GAP:
        return 0.0
    b = params[HALF_BACKLASH]
    cb, sb = params[COS_BETA], params[SIN_BETA]
    lam = cb * (state[0] - state[2] + state[4]) + sb * (state[1] - state[3]) - static_error(t, params)
    dlam = cb * (state[5] - state[7] + state[9]) + sb * (state[6] - state[8]) - static_error_rate(t, params)
    phase = mesh_phase(t, params)
    if mode == DRIVE:
        return fourier_stiffness(stiffness[0], phase) * (lam - b) + params[MESH_DAMPING] * dlam
    return fourier_stiffness(stiffness[1], phase) * (lam + b) + params[MESH_DAMPING] * dlam


@kernel
def impact_force(t, params):
    """Mesh-in impact pulse F_s(t) = c_s Omega_p(t) (1 - tau / Delta tau) for the mesh-cycle
    fraction tau = frac(phi / 2 pi) < Delta tau, else 0 (:mod:`nlrom.lumped.impact`)."""
    coefficient = params[IMPACT_FORCE_PER_SPEED]
    if coefficient == 0.0:
        return 0.0
    tau = mesh_cycle_fraction(t, params)
    fraction = params[IMPACT_FRACTION]
    if tau >= fraction:
        return 0.0
    return coefficient * (params[SPEED_START] + params[ACCELERATION] * t) * (1.0 - tau / fraction)


@kernel
def rhs(t, state, mode, params, stiffness, out):
    """d state / dt with the contact mode frozen; writes into ``out``."""
    rhs_at(t, t, state, mode, params, stiffness, out)


@kernel
def rhs_at(t, t_pulse, state, mode, params, stiffness, out):
    """d state / dt with the impact pulse taken at ``t_pulse``. The impact force F_s is a
    transverse tooth force along the line of action, added to F cos(beta_b). The pulse jumps
    at each mesh-in: :func:`rk4_step` evaluates it just inside its step (right limit at the
    step start, left limit at the step end), so a jump on a step boundary is integrated
    exactly instead of leaking h/6 of the peak into the step before."""
    force = mesh_force(t, state, mode, params, stiffness)
    fy, fz = params[COS_BETA] * force + impact_force(t_pulse, params), params[SIN_BETA] * force
    for i in range(5):
        out[i] = state[5 + i]
    out[5] = (-fy - params[CY_PINION] * state[5] - params[KY_PINION] * state[0]) / params[MASS_PINION]
    out[6] = (-fz - params[CZ_PINION] * state[6] - params[KZ_PINION] * state[1]) / params[MASS_PINION]
    out[7] = (fy - params[CY_GEAR] * state[7] - params[KY_GEAR] * state[2]) / params[MASS_GEAR]
    out[8] = (fz - params[CZ_GEAR] * state[8] - params[KZ_GEAR] * state[3]) / params[MASS_GEAR]
    friction = force * friction_factor(t, params) if mode == DRIVE else 0.0
    out[9] = (params[LOAD_FORCE] - fy - friction) / params[EQUIVALENT_MASS]


@kernel
def rk4_step(t, state, h, mode, params, stiffness, work, out):
    """One classical RK4 step of length h in a frozen mode; ``work`` is (5, n) scratch."""
    n = state.shape[0]
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    inside = 1e-7 * h
    rhs_at(t, t + inside, state, mode, params, stiffness, k1)
    for i in range(n):
        tmp[i] = state[i] + 0.5 * h * k1[i]
    rhs(t + 0.5 * h, tmp, mode, params, stiffness, k2)
    for i in range(n):
        tmp[i] = state[i] + 0.5 * h * k2[i]
    rhs(t + 0.5 * h, tmp, mode, params, stiffness, k3)
    for i in range(n):
        tmp[i] = state[i] + h * k3[i]
    rhs_at(t + h, t + h - inside, tmp, mode, params, stiffness, k4)
    for i in range(n):
        out[i] = state[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@kernel
def crossed_edge(mode, lam, half_backlash):
    """Which gap edge an end-of-step lambda lies across for ``mode``: +1 (lambda = b), -1
    (lambda = -b) or 0 (none)."""
    if mode == DRIVE:
        return 1 if lam <= half_backlash else 0
    if mode == BACK:
        return -1 if lam >= -half_backlash else 0
    if lam > half_backlash:
        return 1
    if lam < -half_backlash:
        return -1
    return 0


@kernel
def mode_after(mode, edge, half_backlash):
    """Contact mode after crossing ``edge`` out of ``mode`` (no gap when b = 0)."""
    if mode == GAP:
        return DRIVE if edge == 1 else BACK
    if half_backlash > 0.0:
        return GAP
    return BACK if mode == DRIVE else DRIVE


@kernel
def integrate(state0, t0, dt, n_steps, record_every, params, stiffness, out_time, out_state, out_mode):
    """Fixed-step RK4 with gap-edge location; records every ``record_every`` steps.

    ``out_time``/``out_state``/``out_mode`` hold ``n_steps // record_every + 1`` records
    (record 0 is the initial state). Returns the number of gap-edge crossings."""
    n = state0.shape[0]
    b = params[HALF_BACKLASH]
    state = state0.copy()
    trial = np.empty(n)
    work = np.empty((5, n))
    t = t0
    mode = contact_mode(mesh_deflection(t, state, params), b)
    out_time[0] = t
    out_state[0, :] = state
    out_mode[0] = mode
    events = 0
    for step in range(1, n_steps + 1):
        t_end = t0 + step * dt
        for _ in range(64):  # at most this many crossings inside one step
            h = t_end - t
            rk4_step(t, state, h, mode, params, stiffness, work, trial)
            edge = crossed_edge(mode, mesh_deflection(t_end, trial, params), b)
            if edge == 0:
                break
            edge_value = b * edge
            g_lo = mesh_deflection(t, state, params) - edge_value
            g_hi = mesh_deflection(t_end, trial, params) - edge_value
            h_lo, h_hi = 0.0, h
            side = 0
            g_tol = 1e-15 * (abs(edge_value) + abs(g_lo) + 1e-12)
            for _ in range(100):
                if g_hi == g_lo:
                    h_mid = 0.5 * (h_lo + h_hi)
                else:
                    h_mid = (h_lo * g_hi - h_hi * g_lo) / (g_hi - g_lo)
                if not (h_lo < h_mid < h_hi):
                    h_mid = 0.5 * (h_lo + h_hi)
                rk4_step(t, state, h_mid, mode, params, stiffness, work, trial)
                g_mid = mesh_deflection(t + h_mid, trial, params) - edge_value
                h_lo, g_lo, h_hi, g_hi, side = illinois_step(h_mid, g_mid, h_lo, g_lo, h_hi, g_hi, side)
                if abs(g_hi) <= g_tol or h_hi - h_lo <= 1e-12 * h:
                    break
            rk4_step(t, state, h_hi, mode, params, stiffness, work, trial)
            state[:] = trial
            t = t + h_hi
            mode = mode_after(mode, edge, b)
            events += 1
        state[:] = trial
        t = t_end
        if step % record_every == 0:
            k = step // record_every
            out_time[k] = t
            out_state[k, :] = state
            out_mode[k] = mode
    return events


@kernel
def record_forces(times, states, modes, params, stiffness, out_force, out_acceleration):
    """Mesh force F and d2 lambda / dt2 at recorded samples (from the equations of motion)."""
    derivative = np.empty(states.shape[1])
    for i in range(times.shape[0]):
        out_force[i] = mesh_force(times[i], states[i], modes[i], params, stiffness)
        rhs(times[i], states[i], modes[i], params, stiffness, derivative)
        out_acceleration[i] = params[COS_BETA] * (derivative[5] - derivative[7] + derivative[9]) + params[SIN_BETA] * (
            derivative[6] - derivative[8]
        )
