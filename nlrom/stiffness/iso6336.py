"""ISO 6336-1:2019 method B mean mesh stiffness and the Gu-Velex-Sainsot-Bruyere (2015) shape
of its fluctuation (REFERENCES.md)."""

from __future__ import annotations

import math

import numpy as np

from nlrom.case import Case
from nlrom.stiffness.series import DEFAULT_HARMONICS, MeshStiffness

#: ISO 6336-1:2019 method B coefficients C1..C9 of q' [mm um / N]
ISO6336_C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)
ISO6336_REFERENCE_MODULUS = 206e9


def _sinc(x: float) -> float:
    return 1.0 if x == 0 else math.sin(math.pi * x) / (math.pi * x)


def gvsb_normalised_harmonics(
    transverse_contact_ratio: float, overlap_ratio: float, harmonics: int = DEFAULT_HARMONICS
) -> tuple[np.ndarray, np.ndarray]:
    """Cos/sin coefficients of k(tau)/k_m for a helical pair (Gu, Velex, Sainsot, Bruyere 2015).

    k(tau)/k_m = 1 + 2 sum_k Xi(k) sinc(k eps_beta) cos(pi k (2 tau - eps_alpha - eps_beta)),
    Xi(k) = (0.7 + 0.09 / (k eps_alpha)^2) sinc(k eps_alpha) - cos(pi k eps_alpha) 0.09 / (k eps_alpha)^2,
    sinc(x) = sin(pi x) / (pi x), tau = t / T_mesh (J. Mech. Des. 137, 063301; REFERENCES.md).
    With phi = 2 pi tau: cos(k phi - psi_k) = cos(psi_k) cos(k phi) + sin(psi_k) sin(k phi),
    psi_k = pi k (eps_alpha + eps_beta)."""
    ea, eb = transverse_contact_ratio, overlap_ratio
    cos_c, sin_c = np.zeros(harmonics), np.zeros(harmonics)
    for k in range(1, harmonics + 1):
        q = 0.09 / (k * ea) ** 2
        xi = (0.7 + q) * _sinc(k * ea) - math.cos(math.pi * k * ea) * q
        amplitude = 2.0 * xi * _sinc(k * eb)
        psi = math.pi * k * (ea + eb)
        cos_c[k - 1], sin_c[k - 1] = amplitude * math.cos(psi), amplitude * math.sin(psi)
    return cos_c, sin_c


def iso6336_mesh_stiffness(case: Case, pair=None) -> dict:
    """ISO 6336-1:2019 method B mean mesh stiffness (REFERENCES.md).

    q' = C1 + C2/zn1 + C3/zn2 + C4 x1 + C5 x1/zn1 + C6 x2 + C7 x2/zn2 + C8 x1^2 + C9 x2^2
    [mm um/N], zn = z / (cos^2(beta_b) cos(beta)); c' = (1/q') C_M C_R C_B cos(beta) (E/206 GPa)
    with C_M = 0.8, C_R = 1 + ln(b_s/b) / (5 exp(s_R / (5 m_n))) (1 for solid blanks, b_s/b
    clipped to [0.2, 1.2]; the smaller of the two gears is used), C_B the mean of both gears'
    [1 + 0.5 (1.2 - h_fP/m_n)][1 - 0.02 (20 - alpha_Pn/deg)];
    c_gamma_alpha = c' (0.75 eps_alpha + 0.25), times 0.9 when eps_alpha < 1.2 [N/(mm um)].

    ISO's stiffness is per unit face width along the transverse line of action (it multiplies
    F_t / b), k_t = c_gamma_alpha b. The lumped model's k acts along the tooth normal, whose
    transverse component carries cos(beta_b) of the force and sees cos(beta_b) of the
    transverse deflection, so k_normal = k_t / cos^2(beta_b).

    Returns a dict with ``transverse_N_per_m``, ``normal_N_per_m`` and the factors."""
    from nlrom.geometry import pair_geometry

    pair = pair or pair_geometry(case)
    p, g = case.pinion, case.gear
    beta = abs(p.helix_angle)
    beta_b = pair.pinion.base_helix_angle
    zn1 = p.teeth / (math.cos(beta_b) ** 2 * math.cos(beta))
    zn2 = g.teeth / (math.cos(beta_b) ** 2 * math.cos(beta))
    x1, x2 = p.profile_shift, g.profile_shift
    c = ISO6336_C
    q = (
        c[0]
        + c[1] / zn1
        + c[2] / zn2
        + c[3] * x1
        + c[4] * x1 / zn1
        + c[5] * x2
        + c[6] * x2 / zn2
        + c[7] * x1**2
        + c[8] * x2**2
    )

    def blank_factor(spec):
        ratio = min(max(spec.web_thickness / spec.face_width, 0.2), 1.2)
        return 1.0 + math.log(ratio) / (5.0 * math.exp(spec.rim_thickness / (5.0 * spec.module)))

    def basic_rack_factor(spec):
        return (1 + 0.5 * (1.2 - spec.dedendum_factor)) * (1 - 0.02 * (20.0 - math.degrees(spec.pressure_angle)))

    c_m, c_r = 0.8, min(blank_factor(p), blank_factor(g))
    c_b = 0.5 * (basic_rack_factor(p) + basic_rack_factor(g))
    single = (1.0 / q) * c_m * c_r * c_b * math.cos(beta) * case.material.youngs_modulus / ISO6336_REFERENCE_MODULUS
    eps_a = pair.transverse_contact_ratio
    c_gamma_alpha = single * (0.75 * eps_a + 0.25) * (0.9 if eps_a < 1.2 else 1.0)
    transverse = c_gamma_alpha * pair.face_width * 1e3 * 1e6
    return {
        "q_prime_mm_um_per_N": q,
        "single_stiffness_N_per_mm_um": single,
        "c_gamma_alpha_N_per_mm_um": c_gamma_alpha,
        "C_R": c_r,
        "C_B": c_b,
        "C_M": c_m,
        "transverse_N_per_m": transverse,
        "normal_N_per_m": transverse / math.cos(beta_b) ** 2,
    }


def iso6336_gvsb_stiffness(case: Case, pair=None, harmonics: int = DEFAULT_HARMONICS) -> MeshStiffness:
    """ISO 6336 method B mean (normal direction) with the GVSB 2015 normalised fluctuation."""
    from nlrom.geometry import pair_geometry

    pair = pair or pair_geometry(case)
    mean = iso6336_mesh_stiffness(case, pair)["normal_N_per_m"]
    cos_c, sin_c = gvsb_normalised_harmonics(pair.transverse_contact_ratio, pair.overlap_ratio, harmonics)
    return MeshStiffness(mean, tuple(mean * cos_c), tuple(mean * sin_c), "iso6336 mean + GVSB 2015 shape")
