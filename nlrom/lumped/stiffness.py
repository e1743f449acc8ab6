"""Mesh stiffness of the lumped helical models as a Fourier series of the mesh phase.

Every stiffness source (case Fourier series, ISO 6336-1 method B with the Gu-Velex-Sainsot-
Bruyere shape, the potential energy method of :mod:`nlrom.lumped.pem`) ends as a :class:`MeshStiffness`:

    k(phi) = k_m + sum_n [A_n cos(n phi) + B_n sin(n phi)],   phi = int_0^t omega_mesh dt,

phi being the mesh phase in radians (2 pi per mesh cycle). The stiffness is the one along the
*normal* to the teeth in the plane of action (the direction of lambda in
:mod:`nlrom.lumped.model`), in N/m.

Seed 000 writes the series as ``k_m + sum k_a_n sin(n z_1 omega_m t + phi_n)``; with
``omega_m = z_1 Omega_p`` already the mesh frequency, the factor z_1 would count the teeth
twice. nlrom reads it as ``sin(n phi + phi_n)`` (n-th mesh harmonic), so
``A_n = k_a_n sin(phi_n)`` and ``B_n = k_a_n cos(phi_n)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nlrom.case import Case, NlromInputError

#: harmonics kept from a shape given in closed form (GVSB) or sampled (PEM)
DEFAULT_HARMONICS = 10

#: ISO 6336-1:2019 method B coefficients C1..C9 of q' [mm um / N]
ISO6336_C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)
ISO6336_REFERENCE_MODULUS = 206e9


@dataclass(frozen=True)
class MeshStiffness:
    """k(phi) = mean + sum_n cos_coefficients[n-1] cos(n phi) + sin_coefficients[n-1] sin(n phi).

    Units N/m, normal direction; ``source`` says where it came from."""

    mean: float
    cos_coefficients: tuple[float, ...] = ()
    sin_coefficients: tuple[float, ...] = ()
    source: str = ""

    def __post_init__(self):
        if len(self.cos_coefficients) != len(self.sin_coefficients):
            raise ValueError("cos_coefficients and sin_coefficients must have the same length")

    @property
    def harmonics(self) -> int:
        return len(self.cos_coefficients)

    @property
    def harmonic_amplitudes(self) -> np.ndarray:
        """|k_n| = sqrt(A_n^2 + B_n^2), n = 1..N (N/m)."""
        return np.hypot(self.cos_coefficients, self.sin_coefficients)

    def evaluate(self, phase) -> np.ndarray:
        """k(phi) at mesh phases ``phase`` (rad), by direct summation."""
        phase = np.asarray(phase, dtype=float)
        value = np.full(phase.shape, self.mean)
        for n, (a, b) in enumerate(zip(self.cos_coefficients, self.sin_coefficients), start=1):
            value = value + a * np.cos(n * phase) + b * np.sin(n * phase)
        return value

    def one_cycle(self, samples: int = 512) -> tuple[np.ndarray, np.ndarray]:
        """(tau, k) over one mesh cycle, tau = phi / (2 pi) in [0, 1)."""
        tau = np.arange(samples) / samples
        return tau, self.evaluate(2 * np.pi * tau)

    def peak_to_peak(self, samples: int = 2048) -> float:
        k = self.one_cycle(samples)[1]
        return float(k.max() - k.min())

    def coefficient_row(self, harmonics: int) -> np.ndarray:
        """[mean, A_1..A_N, B_1..B_N] padded with zeros to ``harmonics`` terms (kernel layout)."""
        if harmonics < self.harmonics:
            raise ValueError(f"need at least {self.harmonics} harmonics")
        row = np.zeros(1 + 2 * harmonics)
        row[0] = self.mean
        row[1:1 + self.harmonics] = self.cos_coefficients
        row[1 + harmonics:1 + harmonics + self.harmonics] = self.sin_coefficients
        return row

    def scaled(self, factor: float) -> "MeshStiffness":
        return MeshStiffness(self.mean * factor, tuple(np.multiply(self.cos_coefficients, factor)),
                             tuple(np.multiply(self.sin_coefficients, factor)), self.source)

    def constant(self) -> "MeshStiffness":
        """The same mean stiffness without fluctuation."""
        return MeshStiffness(self.mean, source=self.source + " (mean only)")


def from_sine_series(mean: float, amplitudes, phases, source: str = "fourier") -> MeshStiffness:
    """Seed 000 form ``k_m + sum_n k_a_n sin(n phi + phi_n)`` -> :class:`MeshStiffness`."""
    amplitudes, phases = np.asarray(amplitudes, float), np.asarray(phases, float)
    if amplitudes.shape != phases.shape:
        raise NlromInputError(f"{len(amplitudes)} stiffness harmonic amplitudes but {len(phases)} phases; "
                              "allowed: as many phases as amplitudes")
    return MeshStiffness(float(mean), tuple(amplitudes * np.sin(phases)), tuple(amplitudes * np.cos(phases)),
                         source)


def from_samples(stiffness_over_cycle, harmonics: int = DEFAULT_HARMONICS, source: str = "") -> MeshStiffness:
    """Fourier coefficients of k sampled at tau = i / N, i = 0..N-1, over one mesh cycle."""
    k = np.asarray(stiffness_over_cycle, float)
    spectrum = np.fft.rfft(k) / len(k)
    harmonics = min(harmonics, len(spectrum) - 1)
    c = spectrum[1:harmonics + 1]
    return MeshStiffness(float(spectrum[0].real), tuple(2 * c.real), tuple(-2 * c.imag), source)


def _sinc(x: float) -> float:
    return 1.0 if x == 0 else math.sin(math.pi * x) / (math.pi * x)


def gvsb_normalised_harmonics(transverse_contact_ratio: float, overlap_ratio: float,
                              harmonics: int = DEFAULT_HARMONICS) -> tuple[np.ndarray, np.ndarray]:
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
    q = (c[0] + c[1] / zn1 + c[2] / zn2 + c[3] * x1 + c[4] * x1 / zn1 + c[5] * x2 + c[6] * x2 / zn2
         + c[7] * x1 ** 2 + c[8] * x2 ** 2)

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
    return {"q_prime_mm_um_per_N": q, "single_stiffness_N_per_mm_um": single,
            "c_gamma_alpha_N_per_mm_um": c_gamma_alpha, "C_R": c_r, "C_B": c_b, "C_M": c_m,
            "transverse_N_per_m": transverse, "normal_N_per_m": transverse / math.cos(beta_b) ** 2}


def iso6336_gvsb_stiffness(case: Case, pair=None, harmonics: int = DEFAULT_HARMONICS) -> MeshStiffness:
    """ISO 6336 method B mean (normal direction) with the GVSB 2015 normalised fluctuation."""
    from nlrom.geometry import pair_geometry

    pair = pair or pair_geometry(case)
    mean = iso6336_mesh_stiffness(case, pair)["normal_N_per_m"]
    cos_c, sin_c = gvsb_normalised_harmonics(pair.transverse_contact_ratio, pair.overlap_ratio, harmonics)
    return MeshStiffness(mean, tuple(mean * cos_c), tuple(mean * sin_c), "iso6336 mean + GVSB 2015 shape")


IMPLEMENTED_SOURCES = ("fourier", "iso6336", "pem", "fe_ltca", "ltca_fit")
FE_LTCA_POSITIONS = 64


def mesh_stiffness_from_case(case: Case, pair=None) -> tuple[MeshStiffness, MeshStiffness]:
    """(drive k1, back k2) from the case's ``[lumped] stiffness_source``.

    * ``fourier``: k1 from ``mesh_stiffness_mean_N_per_m`` / ``_harmonics_`` / ``_phases_deg``;
      k2 from the ``backside_*`` keys, or k2 = k1 when ``backside_stiffness_mean_N_per_m`` is
      absent (seed 000's Model B).
    * ``iso6336``: ISO 6336-1 method B mean with the GVSB shape, k2 = k1.
    * ``pem``: potential energy method by slicing on the real teeth (:mod:`nlrom.lumped.pem`),
      k2 = k1 (symmetric teeth, back side in phase: Model B).
    * ``fe_ltca``: the FE loaded tooth contact analysis of the same gears (:func:`fe_ltca_stiffness`),
      drive k1 and coast k2 from their own LTCA: the back side with its real phase and shape.
    * ``ltca_fit``: seed 001's load-dependent fit of the FE LTCA (:func:`ltca_fit_stiffness`).
    """
    lumped = case.lumped
    source = lumped.stiffness_source
    where = f"{case.path}: [lumped]"
    if source == "fourier":
        if lumped.mesh_stiffness_mean is None:
            raise NlromInputError(f"{where} mesh_stiffness_mean_N_per_m: missing; required for "
                                  "stiffness_source = 'fourier'")
        drive = from_sine_series(lumped.mesh_stiffness_mean, lumped.mesh_stiffness_harmonics,
                                 lumped.mesh_stiffness_phases, "fourier (case)")
        if lumped.backside_stiffness_mean is None:
            return drive, drive
        back = from_sine_series(lumped.backside_stiffness_mean, lumped.backside_stiffness_harmonics,
                                lumped.backside_stiffness_phases, "fourier back side (case)")
        return drive, back
    if source == "iso6336":
        drive = iso6336_gvsb_stiffness(case, pair)
        return drive, drive
    if source == "pem":
        from nlrom.lumped.pem import pem_stiffness

        return pem_stiffness(case, pair)
    if source == "fe_ltca":
        return fe_ltca_stiffness(case)
    if source == "ltca_fit":
        return ltca_fit_stiffness(case)
    raise NlromInputError(f"{where} stiffness_source = {source!r}: not available in the lumped models yet; "
                          f"allowed: one of {', '.join(repr(s) for s in IMPLEMENTED_SOURCES)}")


def fe_ltca_stiffness(case: Case, torque: float | None = None,
                      harmonics: int = DEFAULT_HARMONICS) -> tuple[MeshStiffness, MeshStiffness]:
    """(k1, k2) from the FE LTCA (:func:`nlrom.contact.ltca.mesh_stiffness_study`) at the run
    torque (default: the first of ``[manoeuvre] torques_Nm``, else ``[contact]``), secant F / STE
    of the drive and coast flanks over one mesh cycle (tau = phi / 2 pi, tau = 0 where drive pair
    0 enters contact), turned from the transverse line of action to the tooth normal by
    1 / cos^2(beta_b) as for ISO 6336 above."""
    from nlrom.contact.ltca import mesh_stiffness_study
    from nlrom.geometry import pair_geometry

    torques = case.manoeuvre.torques or case.contact.torques
    torque = torque or (torques[0] if torques else None)
    if torque is None:
        raise NlromInputError(f"{case.path}: [manoeuvre] torques_Nm: missing; stiffness_source = 'fe_ltca' "
                              "needs the torque of the LTCA")
    study = mesh_stiffness_study(case, [torque], FE_LTCA_POSITIONS)
    to_normal = 1.0 / math.cos(pair_geometry(case).pinion.base_helix_angle) ** 2
    drive = from_samples(study.drive.secant_stiffness[0] * to_normal, harmonics, f"FE LTCA drive, {torque:g} N m")
    coast = from_samples(study.coast.secant_stiffness[0] * to_normal, harmonics, f"FE LTCA coast, {torque:g} N m")
    return drive, coast


@dataclass(frozen=True)
class LoadFit:
    """Seed 001's fit Z_j(P) = c1 + c2 P + c3 P^(2/3) of the STE at each mesh position j."""

    loads: np.ndarray  #: (L,) transverse mesh loads P = T / r_b1 of the LTCA, N
    coefficients: np.ndarray  #: (2 flanks, N positions, 3)

    def ste(self, load: float) -> np.ndarray:
        """(2, N) Z(P) of drive and coast flanks."""
        return self.coefficients @ np.array([1.0, load, load ** (2.0 / 3.0)])


def ltca_load_fit(case: Case, positions: int = FE_LTCA_POSITIONS) -> LoadFit:
    """Fit Z_j(P) (seed 001) by least squares to the FE LTCA at the ``[contact] torques_Nm``
    (at least three loads) for the drive and the coast flanks."""
    from nlrom.contact.ltca import mesh_stiffness_study
    from nlrom.geometry import pair_geometry

    torques = sorted(case.contact.torques)
    if len(torques) < 3:
        raise NlromInputError(f"{case.path}: [contact] torques_Nm = {list(torques)}: stiffness_source = 'ltca_fit' "
                              "needs at least three LTCA loads for the fit c1 + c2 P + c3 P^(2/3)")
    study = mesh_stiffness_study(case, torques, positions)
    loads = np.array(torques) / pair_geometry(case).pinion.base_radius
    basis = np.column_stack([np.ones_like(loads), loads, loads ** (2.0 / 3.0)])
    coefficients = np.stack([np.linalg.lstsq(basis, flank.ste, rcond=None)[0].T for flank in (study.drive, study.coast)])
    return LoadFit(loads=loads, coefficients=coefficients)


def ltca_fit_stiffness(case: Case, torque: float | None = None,
                       harmonics: int = DEFAULT_HARMONICS) -> tuple[MeshStiffness, MeshStiffness]:
    """(k1, k2) = P / Z(P) at the run torque from seed 001's load fit of the FE LTCA, turned to
    the tooth normal by 1 / cos^2(beta_b); the fit gives the stiffness at any load from a few
    LTCA runs."""
    from nlrom.geometry import pair_geometry

    pair = pair_geometry(case)
    torques = case.manoeuvre.torques or case.contact.torques
    torque = torque or (torques[0] if torques else None)
    if torque is None:
        raise NlromInputError(f"{case.path}: [manoeuvre] torques_Nm: missing; stiffness_source = 'ltca_fit' needs the "
                              "run torque")
    load = torque / pair.pinion.base_radius
    drive_ste, coast_ste = ltca_load_fit(case).ste(load)
    to_normal = 1.0 / math.cos(pair.pinion.base_helix_angle) ** 2
    return (from_samples(load / drive_ste * to_normal, harmonics, f"LTCA fit drive, {torque:g} N m"),
            from_samples(load / coast_ste * to_normal, harmonics, f"LTCA fit coast, {torque:g} N m"))


def coast_phase_offset(pair) -> float:
    """delta such that the back-side (coast) contact pattern at mesh phase phi is the drive
    pattern at delta - phi (rad).

    The drive pairs sit at xi_A + (tau + n) p_bt on the drive line of action; the coast pairs,
    on the mirror line, move the other way (xi decreases as the pinion turns on), starting from
    xi_c0 at tau = 0 (:meth:`PairGeometry.contact_points` with ``flank='coast'``). With
    symmetric teeth a pair's compliance depends on xi only, so the coast pattern at tau is the
    drive pattern at u = (xi_c0 - xi_A) / p_bt - tau, i.e. delta = 2 pi frac((xi_c0 - xi_A) / p_bt)."""
    points = pair.contact_points(0.0, "coast")
    if not points:
        raise NlromInputError("no coast-flank contact at mesh position 0: cannot place the back-side stiffness")
    u = (points[0].line_of_action_distance - pair.active_start) / pair.base_pitch
    return 2 * math.pi * (u % 1.0)


def reversed_and_shifted(drive: MeshStiffness, delta: float, source: str) -> MeshStiffness:
    """k2(phi) = k1(delta - phi): A'_n = A_n cos(n delta) + B_n sin(n delta),
    B'_n = A_n sin(n delta) - B_n cos(n delta)."""
    n = np.arange(1, drive.harmonics + 1)
    a, b = np.asarray(drive.cos_coefficients), np.asarray(drive.sin_coefficients)
    c, s = np.cos(n * delta), np.sin(n * delta)
    return MeshStiffness(drive.mean, tuple(a * c + b * s), tuple(a * s - b * c), source)


def coast_geometry_back_side(drive: MeshStiffness, pair) -> MeshStiffness:
    """Model A back side of symmetric teeth: the drive-side shape run backwards and placed by
    the coast-flank geometry (:func:`coast_phase_offset`). Same mean and harmonic magnitudes
    as k1, different phases: the distinct k2(t) of seed 000 for gears without flank-specific
    micro-geometry."""
    delta = coast_phase_offset(pair)
    return reversed_and_shifted(drive, delta, drive.source + f" back side reversed, offset {math.degrees(delta):.1f} deg")
