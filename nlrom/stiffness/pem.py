"""Potential energy method (PEM) mesh stiffness of spur and helical pairs by slicing.

[Brake-PEM] and REFERENCES.md (Yang & Lin 1987; Tian 2004; Sainsot, Velex, Duverger 2004),
re-derived here on nlrom's real tooth geometry (rack-generated fillet and involute of
:mod:`nlrom.geometry`) instead of the textbook tooth that starts on the base circle.

**One tooth as a cantilever** (transverse section, unit face width L). Tooth frame: x along
the tooth centre line, y across it; the drive flank is y = +h(x). At a contact point of radius
r_c on the involute, polar angle eta(r_c) (half angular thickness), the normal force F is
tangent to the base circle; it makes the angle

    alpha_1 = alpha(r_c) - eta(r_c),   cos(alpha(r_c)) = r_b / r_c,

with the normal to the centre line (the derivation: the involute's generating line touches
the base circle at polar angle eta - alpha). Its components are F cos(alpha_1) across the
tooth (bending, shear) and F sin(alpha_1) along it (compression). At a section x the moment
is M(x) = F [cos(alpha_1) (x_c - x) - sin(alpha_1) y_c], (x_c, y_c) the contact point, and
the strain energies U = int M^2 / (2 E I) dx + int 1.2 V^2 / (2 G A) dx + int N^2 / (2 E A) dx
with A = 2 h L, I = (2 h)^3 L / 12, G = E / (2 (1 + nu)) give, by U = F^2 / (2 k),

    1/k_b = int_x0^xc [cos(a1) (x_c - x) - sin(a1) y_c]^2 / (E I(x)) dx
    1/k_s = int_x0^xc 1.2 cos^2(a1) / (G A(x)) dx
    1/k_a = int_x0^xc sin^2(a1) / (E A(x)) dx

(with the textbook tooth, x0 on the base circle, these are exactly Tian's (2004) closed forms
in the involute parameter; [Brake-PEM] prints them without the factor 2 of the bending term and
with the slice width multiplying instead of dividing: both are typos, the test
``test_pem_tooth_integrals_match_tian_closed_form`` checks the derivation against Tian's form).
Here x0 = r_f cos(theta_f) is the root-circle chord of the real tooth (theta_f its half angle
on the root circle, from the rack-generated fillet), and h(x) follows the generated fillet and
the involute. E is used as in Tian (plane stress; wide faces would take E / (1 - nu^2)).

**Fillet foundation** (Sainsot, Velex, Duverger 2004, coefficients of REFERENCES.md):

    1/k_f = cos^2(a1) / (E L) [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2(a1))],
    X* = A/theta_f^2 + B h_f^2 + C h_f/theta_f + D/theta_f + E h_f + F,  h_f = r_f / r_int,

u_f the distance from the root chord to the point where the force line crosses the centre
line, S_f = 2 r_f theta_f the root thickness, r_int the bore radius for a solid blank (web as
wide as the face) or r_f minus the rim thickness otherwise. [Brake-PEM] writes "beta" for the
load angle in 1/k_f; it is alpha_1 (the force's angle, as in Sainsot's paper).

**Hertz** (Yang & Lin): k_h = pi E L / (4 (1 - nu^2)) for the pair, L the contact length.

**Pair and slices.** A helical pair is cut into N transverse slices of axial width dw; each is
the transverse spur pair, its section at axial position w turned so that its contact point
on the line of action moves by w tan(beta_b) (as in :meth:`PairGeometry.contact_points`).
A slice's contact line has length dw / cos(beta_b) along the tooth. The lumped models need k
along the tooth normal (the direction of lambda): the tooth deflections (bending, shear,
compression, foundation) are transverse and carry the transverse force F cos(beta_b), and
their transverse displacement projects on the normal by cos(beta_b), so a slice's normal
compliance is

    c_n = 4 (1 - nu^2) cos(beta_b) / (pi E dw) + cos^2(beta_b) sum_{p, g} (c_b + c_s + c_a + c_f) / dw,

(c per unit width), and the mesh stiffness k(tau) = sum over slices and tooth pairs in contact
of 1 / c_n (slices and pairs act in parallel; [Brake-PEM]'s "sum of the series stiffnesses" and its
L(t) are the spur-slice sum written for a uniform load per length). ``transverse`` stiffness
k_t = k_n cos^2(beta_b) is what ISO 6336 and [Brake-PEM] tabulate. The paper's closed-form L(t)
is not used: the contact length is the sum of the active slices, which is exact for the
rack-generated teeth (the test checks it against L(t) = total active length).

Mesh position tau in [0, 1): the mid-plane contact of tooth pair 0 at xi_A + tau p_bt
(:meth:`PairGeometry.pinion_angle`), so phi = 2 pi tau is the lumped models' mesh phase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nlrom.case import Case
from nlrom.errors import NlromInputError

#: Sainsot, Velex, Duverger (2004) coefficients A..F of L*, M*, P*, Q* (REFERENCES.md)
SAINSOT_COEFFICIENTS = {
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}

#: Gauss-Legendre points of the section integrals
QUADRATURE_POINTS = 96


def sainsot_coefficient(name: str, theta_f: float, h_f: float) -> float:
    """X* = A / theta_f^2 + B h_f^2 + C h_f / theta_f + D / theta_f + E h_f + F."""
    a, b, c, d, e, f = SAINSOT_COEFFICIENTS[name]
    return a / theta_f**2 + b * h_f**2 + c * h_f / theta_f + d / theta_f + e * h_f + f


@dataclass(frozen=True)
class ToothSection:
    """Half thickness h(x) of one tooth along its centre line, from the root chord x0 up."""

    x: np.ndarray  #: centre-line coordinate (m), increasing
    half_thickness: np.ndarray  #: h(x) (m)
    root_chord: float  #: x0 (m)
    root_half_angle: float  #: theta_f (rad)
    root_radius: float
    inner_radius: float  #: r_int of the foundation formula

    def h(self, x):
        return np.interp(x, self.x, self.half_thickness)


def real_tooth_section(gear, spec, samples: int = 400) -> ToothSection:
    """Section of the rack-generated tooth: fillet from :func:`tooth_profile`, involute analytic."""
    from nlrom.geometry.gear import tooth_profile

    profile = tooth_profile(gear, points_per_curve=samples)
    fillet = profile.fillet
    theta_f = float(np.arctan2(fillet[0, 1], fillet[0, 0]))
    radii = np.linspace(gear.form_radius, gear.tip_radius, samples)
    eta = gear.half_angle_at(radii)
    x = np.concatenate([fillet[:-1, 0], radii * np.cos(eta)])
    y = np.concatenate([fillet[:-1, 1], radii * np.sin(eta)])
    if np.any(np.diff(x) <= 0):
        order = np.argsort(x)
        x, y = x[order], y[order]
    return ToothSection(x, y, float(x[0]), theta_f, gear.root_radius, foundation_inner_radius(gear, spec))


def foundation_inner_radius(gear, spec) -> float:
    """r_int of Sainsot's formula: the bore radius for a solid blank (web as wide as the face),
    else the rim's inner radius r_f - rim thickness. Sainsot's body is clamped there, so a
    larger body between tooth root and r_int is *more* compliant (h_f = r_f / r_int grows)."""
    solid = spec.web_thickness >= spec.face_width
    inner = spec.bore_diameter / 2 if solid else gear.root_radius - spec.rim_thickness
    if not 0 < inner < gear.root_radius:
        key = "bore_diameter_mm" if solid else "rim_thickness_mm"
        raise NlromInputError(
            f"[{gear.name}] {key}: the foundation's inner radius {inner * 1e3:.4f} mm is not "
            f"inside the root circle ({gear.root_radius * 1e3:.4f} mm); allowed: 0 < r_int < r_f"
        )
    return float(inner)


def base_circle_tooth_section(gear, inner_radius: float, samples: int = 2000) -> ToothSection:
    """Textbook tooth of Tian (2004) / Chaari (2009): the involute continued down to the base
    circle and clamped there (x0 = r_b cos(alpha_2), alpha_2 = half angle on the base circle);
    the foundation then sits on the base circle (theta_f = alpha_2)."""
    radii = gear.base_radius * (1 + np.linspace(0, 1, samples) ** 2 * (gear.tip_radius / gear.base_radius - 1))
    eta = gear.half_angle_at(radii)
    alpha_2 = gear.base_half_angle
    return ToothSection(
        radii * np.cos(eta),
        radii * np.sin(eta),
        gear.base_radius * math.cos(alpha_2),
        alpha_2,
        gear.base_radius,
        inner_radius,
    )


def tooth_compliances(gear, section: ToothSection, contact_radius, youngs_modulus: float, poisson_ratio: float) -> dict:
    """Bending, shear, axial and foundation compliances times face width (m^2/N) of one tooth
    loaded on its involute at ``contact_radius`` (array), by Gauss-Legendre quadrature."""
    r_c = np.atleast_1d(np.asarray(contact_radius, float))
    alpha = np.arccos(gear.base_radius / r_c)
    eta = gear.half_angle_at(r_c)
    a1 = alpha - eta
    x_c, y_c = r_c * np.cos(eta), r_c * np.sin(eta)
    x0 = section.root_chord
    nodes, weights = np.polynomial.legendre.leggauss(QUADRATURE_POINTS)
    # x = x0 + (x_c - x0) s^2 with s in [0, 1] clusters points near the root, where h varies fastest
    s = 0.5 * (nodes + 1.0)
    ws = 0.5 * weights
    length = (x_c - x0)[:, None]
    x = x0 + length * s[None, :] ** 2
    dx = 2.0 * length * s[None, :] * ws[None, :]
    h = section.h(x)
    e, g = youngs_modulus, youngs_modulus / (2 * (1 + poisson_ratio))
    inertia = 2.0 * h**3 / 3.0  # (2h)^3 / 12 per unit width
    area = 2.0 * h
    c1, s1 = np.cos(a1)[:, None], np.sin(a1)[:, None]
    moment = c1 * (x_c[:, None] - x) - s1 * y_c[:, None]
    bending = np.sum(moment**2 / (e * inertia) * dx, axis=1)
    shear = np.sum(1.2 * c1**2 / (g * area) * dx, axis=1)
    axial = np.sum(s1**2 / (e * area) * dx, axis=1)
    theta_f = section.root_half_angle
    h_f = section.root_radius / section.inner_radius
    u_f = x_c - y_c * np.tan(a1) - x0
    s_f = 2.0 * section.root_radius * theta_f
    star = {k: sainsot_coefficient(k, theta_f, h_f) for k in SAINSOT_COEFFICIENTS}
    foundation = (
        np.cos(a1) ** 2
        / e
        * (star["L"] * (u_f / s_f) ** 2 + star["M"] * (u_f / s_f) + star["P"] * (1 + star["Q"] * np.tan(a1) ** 2))
    )
    return {
        "bending": bending,
        "shear": shear,
        "axial": axial,
        "foundation": foundation,
        "load_angle": a1,
        "h_f": h_f,
        "theta_f": theta_f,
    }


def hertz_compliance(youngs_modulus: float, poisson_ratio: float) -> float:
    """1 / k_h times contact length: 4 (1 - nu^2) / (pi E) (m^2/N)."""
    return 4.0 * (1 - poisson_ratio**2) / (math.pi * youngs_modulus)


@dataclass(frozen=True)
class PemStiffness:
    """k(tau) over one mesh cycle along the tooth normal (N/m), with what made it."""

    tau: np.ndarray
    normal: np.ndarray
    base_helix_angle: float
    contact_length: np.ndarray  #: total contact-line length (m) at tau
    pairs_in_contact: np.ndarray  #: mid-plane tooth pairs in contact at tau
    slices: int

    @property
    def transverse(self) -> np.ndarray:
        """k_t = k_n cos^2(beta_b): along the transverse line of action (ISO 6336's direction)."""
        return self.normal * math.cos(self.base_helix_angle) ** 2


def pem_mesh_stiffness(
    case: Case, pair=None, positions: int = 128, slices: int | None = None, tooth: str = "real", flank: str = "drive"
) -> PemStiffness:
    """PEM mesh stiffness of the case's pair over one mesh cycle (see the module docstring).

    ``tooth`` = ``'real'`` (rack-generated fillet, clamped on the root circle) or ``'base'``
    (Tian/Chaari textbook tooth clamped on the base circle). ``flank`` = ``'drive'`` or
    ``'coast'``: the coast flanks of a symmetric tooth have the same compliance; the coast mesh
    cycle is shifted along the line of action by the backlash-free coast geometry, which the
    caller applies (see :func:`pem_back_side`)."""
    from nlrom.geometry import pair_geometry

    pair = pair or pair_geometry(case)
    if positions < 8:
        raise NlromInputError(f"PEM positions = {positions}: allowed at least 8 per mesh cycle")
    e, nu = case.material.youngs_modulus, case.material.poisson_ratio
    beta_b = pair.pinion.base_helix_angle
    face = pair.face_width
    if slices is None:
        slices = 1 if beta_b == 0 else 80
    dw = face / slices
    w = (np.arange(slices) + 0.5) * dw - face / 2
    shift = w * math.tan(beta_b)  # contact point moves along the line of action

    xi_a, xi_e, pbt = pair.active_start, pair.active_end, pair.base_pitch
    # pinion roll distance grid over the active line; gear one follows
    grid = np.linspace(xi_a, xi_e, 257)
    sections = []
    for gear, spec, roll in (
        (pair.pinion, case.pinion, grid),
        (pair.gear, case.gear, pair.line_of_action_length - grid),
    ):
        if tooth == "real":
            section = real_tooth_section(gear, spec)
        elif tooth == "base":
            section = base_circle_tooth_section(gear, foundation_inner_radius(gear, spec))
        else:
            raise ValueError(f"tooth must be 'real' or 'base', not {tooth!r}")
        c = tooth_compliances(gear, section, np.hypot(gear.base_radius, roll), e, nu)
        sections.append(c["bending"] + c["shear"] + c["axial"] + c["foundation"])
    tooth_unit = sections[0] + sections[1]  # per unit width, transverse, both teeth, on the grid
    hertz_unit = hertz_compliance(e, nu) * math.cos(beta_b)  # normal, per unit axial width
    tau = np.arange(positions) / positions
    n_lo = math.floor((xi_a - shift.max() - xi_e) / pbt) - 1
    n_hi = math.ceil((xi_e - shift.min() - xi_a) / pbt) + 1
    normal = np.zeros(positions)
    length = np.zeros(positions)
    pairs = np.zeros(positions, dtype=int)
    for i, t in enumerate(tau):
        for n in range(n_lo, n_hi + 1):
            xi = xi_a + (t + n) * pbt + shift
            active = (xi >= xi_a - 1e-12) & (xi <= xi_e + 1e-12)
            if not active.any():
                continue
            unit = hertz_unit + math.cos(beta_b) ** 2 * np.interp(xi[active], grid, tooth_unit)
            normal[i] += float(np.sum(dw / unit))
            length[i] += active.sum() * dw / math.cos(beta_b)
            mid = xi_a + (t + n) * pbt
            pairs[i] += int(xi_a - 1e-12 <= mid <= xi_e + 1e-12)
    return PemStiffness(tau, normal, beta_b, length, pairs, slices)


def pem_stiffness(case: Case, pair=None, harmonics: int | None = None, positions: int = 128):
    """(drive k1, back k2) :class:`~nlrom.stiffness.series.MeshStiffness` from the PEM.

    The teeth are symmetric (same rack on both sides), so the coast flanks have the same
    compliance as the drive flanks and k2 = k1 as a function of the coast mesh position; the
    back-side contact is taken in phase with the drive side (Model B) unless the case gives a
    back-side Fourier series."""
    from nlrom.stiffness.series import DEFAULT_HARMONICS, from_samples

    result = pem_mesh_stiffness(case, pair, positions=positions)
    drive = from_samples(
        result.normal, harmonics or DEFAULT_HARMONICS, f"pem ({result.slices} slices, real tooth, Sainsot foundation)"
    )
    return drive, drive
