"""Potential energy method mesh stiffness (nlrom.stiffness.pem): derivation, spur limit, [Brake-PEM] trends."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad

from conftest import CASES
from nlrom.case import load_case
from nlrom.geometry import pair_geometry
from nlrom.stiffness import pem
from nlrom.stiffness.iso6336 import iso6336_mesh_stiffness
from nlrom.lumped.stiffness import mesh_stiffness_from_case


@pytest.fixture(scope="module")
def brake():
    return load_case(CASES / "brake_helical.toml")


def _variant(case, helix_deg=None, face_mm=None, teeth=None):
    p, g = case.pinion, case.gear
    if helix_deg is not None:
        p = dataclasses.replace(p, helix_angle=math.radians(helix_deg))
        g = dataclasses.replace(g, helix_angle=-math.radians(helix_deg))
    if face_mm is not None:
        p = dataclasses.replace(p, face_width=face_mm * 1e-3, web_thickness=face_mm * 1e-3)
        g = dataclasses.replace(g, face_width=face_mm * 1e-3, web_thickness=face_mm * 1e-3)
    if teeth is not None:  # bores scaled with the blank: same h_f = r_f / r_int
        p = dataclasses.replace(p, teeth=teeth[0], bore_diameter=p.bore_diameter * teeth[0] / p.teeth)
        g = dataclasses.replace(g, teeth=teeth[1], bore_diameter=g.bore_diameter * teeth[1] / g.teeth)
    return dataclasses.replace(case, pinion=p, gear=g)


def test_pem_tooth_integrals_match_tian_closed_form(brake):
    """On the textbook tooth (involute down to the base circle, clamped there) the section
    integrals equal Tian's (2004) closed forms in the involute parameter alpha, from -alpha_1
    to alpha_2 (scipy quad at rtol 1e-12): measured agreement about 1e-8 to 1e-7 (bar 1e-6)."""
    pair = pair_geometry(brake)
    gear, e, nu = pair.pinion, brake.material.youngs_modulus, brake.material.poisson_ratio
    section = pem.base_circle_tooth_section(gear, inner_radius=0.006)
    radii = np.array(
        [gear.form_radius, gear.pitch_radius, 0.5 * (gear.pitch_radius + gear.tip_radius), gear.tip_radius]
    )
    out = pem.tooth_compliances(gear, section, radii, e, nu)
    a2 = gear.base_half_angle
    for i in range(len(radii)):
        a1 = out["load_angle"][i]

        def den(a):
            return math.sin(a) + (a2 - a) * math.cos(a)

        tian = {
            "bending": lambda a: (
                3
                * (1 + math.cos(a1) * ((a2 - a) * math.sin(a) - math.cos(a))) ** 2
                * (a2 - a)
                * math.cos(a)
                / (2 * e * den(a) ** 3)
            ),
            "shear": lambda a: 1.2 * (1 + nu) * (a2 - a) * math.cos(a) * math.cos(a1) ** 2 / (e * den(a)),
            "axial": lambda a: (a2 - a) * math.cos(a) * math.sin(a1) ** 2 / (2 * e * den(a)),
        }
        for name, f in tian.items():
            reference = quad(f, -a1, a2, epsabs=0, epsrel=1e-12, limit=200)[0]
            assert out[name][i] == pytest.approx(reference, rel=1e-6), (name, radii[i])


def test_pem_spur_limit_against_published_formulation_and_iso(brake):
    """Spur limit (beta = 0) of the brake pair (18/45, m 2 mm, b 25 mm, standard rack).

    Published reference: the PEM of Chaari, Fakhfakh, Haddar (2009, Eur. J. Mech. A/Solids
    28, 461) = Tian's (2004) tooth clamped on the base circle + Sainsot (2004) foundation +
    Yang-Lin Hertz, evaluated here independently (its integrals are checked against Tian's
    closed form above). nlrom's real rack-generated tooth is clamped on the root circle
    instead, which adds the compliance of the fillet between root and base circle (z = 18:
    root 16.32 mm < base 17.59 mm). Measured: mean 4.642e8 vs 4.915e8 N/m (-5.6 %),
    single-pair 3.091e8 vs 3.143e8 N/m (-1.7 %), double-pair peak -6.2 %; bound 10 %, the
    agreement [Brake-PEM] claims against its literature. Single-pair stiffness per face width
    12.36 N/(mm um) vs ISO 6336-1 c' = 12.66 (-2.4 %, ISO's c' includes C_M = 0.8 on the
    theoretical 1/q' = 16.2); ISO c_gamma_alpha b = 4.668e8 vs PEM mean (-0.6 %)."""
    spur = _variant(brake, helix_deg=0.0)
    pair = pair_geometry(spur)
    real = pem.pem_mesh_stiffness(spur, pair)
    base = pem.pem_mesh_stiffness(spur, pair, tooth="base")
    assert real.slices == 1
    # constant stiffness stretches: one pair 2 - eps_alpha of the cycle, two pairs eps_alpha - 1
    single = real.pairs_in_contact == 1
    assert single.mean() == pytest.approx(2 - pair.transverse_contact_ratio, abs=1.5 / len(real.tau))
    assert real.normal.mean() == pytest.approx(base.normal.mean(), rel=0.10)
    assert real.normal[single].min() == pytest.approx(base.normal[base.pairs_in_contact == 1].min(), rel=0.10)
    assert real.normal.max() == pytest.approx(base.normal.max(), rel=0.10)
    # fillet below the base circle makes the real tooth softer, never stiffer
    assert real.normal.mean() < base.normal.mean()
    iso = iso6336_mesh_stiffness(spur, pair)
    single_per_width = real.normal[single].min() / (pair.face_width * 1e3) / 1e6
    assert single_per_width == pytest.approx(iso["single_stiffness_N_per_mm_um"], rel=0.20)
    assert real.normal.mean() == pytest.approx(iso["transverse_N_per_m"], rel=0.20)


def test_pem_contact_length_is_exact(brake):
    """The slices' contact length averages b eps_alpha / cos(beta_b) over a mesh cycle (total
    length of the contact lines in the plane of action), the quantity [Brake-PEM]'s L(t) writes."""
    pair = pair_geometry(brake)
    result = pem.pem_mesh_stiffness(brake, pair, positions=256, slices=200)
    expected = pair.face_width * pair.transverse_contact_ratio / math.cos(pair.pinion.base_helix_angle)
    assert result.contact_length.mean() == pytest.approx(expected, rel=5e-3)


def test_pem_trends_of_seed_002(brake):
    """[Brake-PEM]'s parameter studies (its absolute values are not trusted): the transverse mean
    stiffness (ISO's and [Brake-PEM]'s direction) falls with the helix angle 11 -> 20 deg
    (measured 4.605, 4.579, 4.543, 4.495 e8 N/m at 40 slices; the normal-direction k_n = k_t / cos^2(beta_b)
    used by the 6-DOF model rises, 4.76 -> 5.01 e8), rises almost linearly with face width
    16 -> 28 mm, and rises with tooth number (z_p = z_g = 16, 22, 28, 34, bores scaled with
    the blank so that h_f = r_f / r_int stays put: measured 4.03, 4.42, 4.64, 4.78 e8 N/m).
    With the bores held (12 and 30 mm) Sainsot's body, clamped at the bore, grows with the
    blank and its compliance wins: 4.56, 4.59, 4.31, 3.91 e8 N/m, so the paper's trend is a
    tooth-number effect at constant blank proportions, not at a constant bore."""

    def mean(case, direction="transverse"):
        r = pem.pem_mesh_stiffness(case, positions=64, slices=40)
        return float(getattr(r, direction).mean())

    helix = [mean(_variant(brake, helix_deg=b)) for b in (11, 14, 17, 20)]
    assert np.all(np.diff(helix) < 0)
    faces = [mean(_variant(brake, face_mm=b)) for b in (16, 20, 24, 28)]
    assert np.all(np.diff(faces) > 0)
    per_width = np.array(faces) / np.array([16, 20, 24, 28])
    assert np.ptp(per_width) / per_width.mean() < 0.05  # almost linear
    teeth = [mean(_variant(brake, teeth=(z, z))) for z in (16, 22, 28, 34)]
    assert np.all(np.diff(teeth) > 0)


def test_pem_is_the_brake_case_source(brake):
    drive, back = mesh_stiffness_from_case(brake)
    assert drive.source.startswith("pem") and back is drive
    direct = pem.pem_mesh_stiffness(brake)
    assert drive.mean == pytest.approx(direct.normal.mean(), rel=1e-12)
    # the helical pair's fluctuation is far smaller than the spur pair's (eps_beta = 1.16)
    spur = pem.pem_mesh_stiffness(_variant(brake, helix_deg=0.0))
    assert np.ptp(direct.normal) < 0.3 * np.ptp(spur.normal)
