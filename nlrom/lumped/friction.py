"""Tooth friction and static-transmission-error excitation: [Friction-5DOF]'s 5-DOF helical model.

The lumped pair of :mod:`nlrom.lumped.model` carries five coordinates once the rigid-body
rotation is removed: y_p, y_g (transverse, along the line of action), z_p, z_g (axial) and
the relative torsion x = R_bp theta_p - R_bg theta_g. [Friction-5DOF] adds tooth friction and an STE
excitation to exactly this set; its printed equations are garbled (letters lost, signs and
arms inconsistent), so they are re-derived here.

Friction (transverse construction, as [Friction-5DOF]):

* Sliding. For parallel axes the relative velocity of the flanks lies in the transverse plane
  and has no component along the tooth normal, so it is perpendicular to the plane of action:
  V = Omega_p s_p - Omega_g s_g, with s_p = |T1 C| and s_g = |T2 C| = L - s_p the distances of
  the contact point C from the base tangent points (L = T1 T2). V vanishes at the pitch point
  (s_p / s_g = R_bp / R_bg) and changes sign there: eta = sign(V) reverses the friction.
  nlrom takes the prescribed mean speeds (Omega_g = Omega_p R_bp / R_bg); the vibratory speeds
  are micro-radians per second against them.
* Friction arms. A force F_f perpendicular to the plane of action at C has the moment arm s_p
  about the pinion axis (O_p T1 is perpendicular to the line of action) and s_g about the gear
  axis ([Friction-5DOF]'s s_p(t), s_g(t); its s_g carries a sign slip: s_g = L - s_p is used).
* Pairs. The mesh cycle tau = frac(phi / 2 pi) starts when a pair enters at s_A (the start of
  active contact). Pair j sits at s_p,j = s_A + p_bt (tau + j) and is in contact while
  tau + j < eps_alpha: two pairs (double contact) for tau < eps_alpha - 1, one afterwards
  ([Friction-5DOF]'s alternating single and double contact; the transverse contact ratio, as in the
  paper). The normal force is shared equally between the pairs in contact.
* Coefficient: Buckingham mu(V) = 0.05 exp(-3.175 |V|) + 0.01 sqrt(|V|), V in m/s ([Friction-5DOF]).
  Note mu(0) = 0.05: the friction force does not vanish at the pitch point, it jumps from
  -mu N to +mu N (the paper's "mu = 0 at the pitch point" is not what its formula gives).
* Equation of x. The moments -mu N eta s_p on the pinion and +mu N eta s_g on the gear (in
  each body's sense of rotation; the friction opposes the pinion flank's sliding) give, with
  x'' = R_bp theta_p'' - R_bg theta_g'' and 1/m_e = R_bp^2/I_p + R_bg^2/I_g,

      m_e x'' = F_load - F cos(beta_b) - F sum_j (1/n) mu_j eta_j (g_p s_p,j + g_g s_g,j),
      g_p = m_e R_bp / I_p,  g_g = m_e R_bg / I_g            ([Friction-5DOF]'s friction arms g_p, g_g)

  in drive contact (F > 0); the coast flank's friction is not modelled (back contacts are
  short impacts). Friction perpendicular to the plane of action also loads the bearings in
  that direction; the 5-DOF model has no coordinate there (rigid in that direction).
  The friction changes the rigid-body torque balance (a mean loss torque); the speed stays
  prescribed, i.e. the motor supplies it.

STE excitation: e(phi) = e_a cos(phi) along the tooth normal; the mesh spring feels lambda - e,
F = k f(lambda - e) + c_m (lambda' - e'). In [Friction-5DOF]'s non-dimensional form (time
omega_n t, displacements / b) this is the term f_aT Omega_h^2 cos(Omega_h tau) of the relative
coordinate, f_aT = e_a / b.
"""

from __future__ import annotations

import math

import numpy as np


def with_friction(model, pair, friction_scale: float = 1.0, static_error_amplitude: float = 0.0):
    """The model with tooth friction (``friction_scale`` times Buckingham's mu; 0: none) and
    the STE amplitude e_a (m) from the pair's geometry."""
    from nlrom.errors import NlromInputError

    if not pair.transverse_contact_ratio < 4:
        raise NlromInputError(
            f"transverse contact ratio {pair.transverse_contact_ratio:.3f}: the friction model "
            "handles up to 4 pairs; allowed: < 4"
        )
    if friction_scale < 0 or static_error_amplitude < 0:
        raise NlromInputError("friction scale and STE amplitude: allowed: >= 0")
    return model.with_changes(
        friction_scale=float(friction_scale),
        static_error_amplitude=float(static_error_amplitude),
        contact_ratio=pair.transverse_contact_ratio,
        path_start=pair.active_start,
        base_pitch=pair.base_pitch,
        line_of_action_length=pair.line_of_action_length,
    )


def buckingham(sliding_speed):
    """mu(V) = 0.05 exp(-3.175 |V|) + 0.01 sqrt(|V|) (numpy)."""
    v = np.abs(sliding_speed)
    return 0.05 * np.exp(-3.175 * v) + 0.01 * np.sqrt(v)


def pair_contacts(model, tau: float, pinion_speed: float) -> list[dict]:
    """Pairs in contact at mesh-cycle fraction ``tau`` (plain numpy, the twin of the kernel's
    :func:`nlrom.lumped.kernels.friction_factor`): s_p, s_g, V, mu, eta, share."""
    tau = tau % 1.0
    active = [j for j in range(4) if tau + j < model.contact_ratio]
    ratio = model.pinion_base_radius / model.gear_base_radius
    rows = []
    for j in active:
        s_p = model.path_start + model.base_pitch * (tau + j)
        s_g = model.line_of_action_length - s_p
        v = pinion_speed * (s_p - ratio * s_g)
        rows.append(
            {
                "pair": j,
                "s_p": s_p,
                "s_g": s_g,
                "sliding_speed": v,
                "mu": float(buckingham(v)),
                "eta": float(np.sign(v)),
                "share": 1.0 / len(active),
            }
        )
    return rows


def friction_generalised_force(model, tau: float, pinion_speed: float, normal_force: float) -> float:
    """The friction term of m_e x'': F sum_j share_j mu_j eta_j (g_p s_p,j + g_g s_g,j) times the
    friction scale (N); numpy twin of the kernel."""
    me = model.equivalent_mass
    g_p, g_g = me * model.pinion_base_radius / model.pinion_inertia, me * model.gear_base_radius / model.gear_inertia
    total = sum(
        r["share"] * r["mu"] * r["eta"] * (g_p * r["s_p"] + g_g * r["s_g"])
        for r in pair_contacts(model, tau, pinion_speed)
    )
    return model.friction_scale * normal_force * total


def friction_moments(model, tau: float, pinion_speed: float, normal_force: float) -> tuple[float, float]:
    """(M_p, M_g): friction moments on pinion and gear, each in its own sense of rotation
    (M_p = -sum share mu eta N s_p, M_g = +sum share mu eta N s_g)."""
    rows = pair_contacts(model, tau, pinion_speed)
    m_p = -sum(r["share"] * r["mu"] * r["eta"] * normal_force * r["s_p"] for r in rows)
    m_g = sum(r["share"] * r["mu"] * r["eta"] * normal_force * r["s_g"] for r in rows)
    return model.friction_scale * m_p, model.friction_scale * m_g


def nondimensional_parameters(model) -> dict:
    """[Friction-5DOF]'s non-dimensional groups of a model: omega_n = sqrt(k_m / m_e), b, f_m =
    F / (k_m b) (F the normal load), k_k = |k_1| / k_m, f_aT = e_a / b, zeta_m."""
    k = model.drive_stiffness
    omega_n = math.sqrt(k.mean * math.cos(model.base_helix_angle) ** 2 / model.equivalent_mass)
    b = model.half_backlash
    force = model.load_force() / math.cos(model.base_helix_angle)
    return {
        "omega_n_rad_s": omega_n,
        "half_backlash_m": b,
        "mean_load_ratio": force / (k.mean * b) if b > 0 else math.inf,
        "stiffness_fluctuation": float(k.harmonic_amplitudes[0] / k.mean) if k.harmonics else 0.0,
        "static_error_amplitude_ratio": model.static_error_amplitude / b if b > 0 else math.inf,
        "mesh_damping_ratio": model.mesh_damping_ratio,
    }
