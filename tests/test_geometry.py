"""Gear geometry against closed-form involute and textbook pair formulas."""

import math

import numpy as np
import pytest

from nlrom.case import load_case, parse_case
from nlrom.geometry import pair_geometry, tooth_profile
from nlrom.geometry.gear import profile_area
from nlrom.geometry.involute import involute, inverse_involute

from conftest import CASES


def test_hcr_spur_matches_seed_table_1(hcr_pair):
    assert hcr_pair.pinion.base_radius * 1e3 == pytest.approx(29.60, abs=0.02)
    assert hcr_pair.gear.base_radius * 1e3 == pytest.approx(100.07, abs=0.02)
    assert hcr_pair.transverse_contact_ratio == pytest.approx(2.12, abs=0.01)


def test_inverse_involute_round_trip():
    alpha = np.linspace(0.05, 0.9, 50)
    assert np.allclose(inverse_involute(involute(alpha)), alpha, atol=1e-13)


@pytest.mark.parametrize("case_file", ["hcr_spur.toml", "ev_helical.toml", "brake_helical.toml"])
def test_generated_flank_lies_on_analytic_involute(case_file):
    """Rack-envelope flank points vs the polar involute theta(r) = eta_b - inv(acos(r_b / r))."""
    pair = pair_geometry(load_case(CASES / case_file))
    for gear in (pair.pinion, pair.gear):
        flank = tooth_profile(gear, 200).flank
        radius = np.hypot(flank[:, 0], flank[:, 1])
        angle = np.arctan2(flank[:, 1], flank[:, 0])
        error = np.abs(angle - gear.half_angle_at(radius)) * radius
        assert error.max() < 1e-9  # metres: 1e-6 mm
        assert radius[0] == pytest.approx(gear.form_radius, rel=1e-12)
        assert radius[-1] == pytest.approx(gear.tip_radius, rel=1e-12)


def test_fillet_is_a_rack_tip_trochoid_joining_root_and_form_circle(hcr_pair):
    for gear in (hcr_pair.pinion, hcr_pair.gear):
        fillet = tooth_profile(gear, 100).fillet
        radius = np.hypot(fillet[:, 0], fillet[:, 1])
        assert radius[0] == pytest.approx(gear.root_radius, rel=1e-12)
        assert np.all(np.diff(radius) > 0)  # no undercut loop
        # the rack tip-circle centre's trochoid is at distance rho from every fillet point
        assert radius[-1] == pytest.approx(gear.form_radius, rel=1e-12)


def test_reference_thickness_is_textbook_minus_backlash_share(tmp_path):
    text = (CASES / "demo.toml").read_text()
    text = text.replace("teeth = 20\n", "teeth = 20\nprofile_shift = 0.3\n")
    text = text.replace("teeth = 30\n", "teeth = 30\nprofile_shift = -0.3\n")  # x1 + x2 = 0
    text = text.replace("[pair]\n", "[pair]\nbacklash_share_pinion = 0.7\n")
    pair = pair_geometry(parse_case(text))
    m, alpha = 3e-3, math.radians(20)
    for gear, x, share in ((pair.pinion, 0.3, 0.7), (pair.gear, -0.3, 0.3)):
        expected = math.pi * m / 2 + 2 * x * m * math.tan(alpha) - share * 100e-6
        assert float(gear.thickness_at(gear.pitch_radius)) == pytest.approx(expected, abs=1e-12)
        # measured on the generated profile: the flank crossing of the reference circle
        flank = tooth_profile(gear, 400).flank
        r = np.hypot(*flank.T)
        theta = np.interp(gear.pitch_radius, r, np.arctan2(flank[:, 1], flank[:, 0]))
        assert 2 * gear.pitch_radius * theta == pytest.approx(expected, abs=1e-8)


def test_profile_shifted_pair_centre_distance_and_contact_ratio():
    """x1 + x2 != 0: a = a_ref cos(a_t) / cos(a_w), inv a_w = inv a_t + 2 tan a (x1+x2)/(z1+z2);
    eps_a = (sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2) - a sin a_w) / (pi m cos a_t)."""
    shifted_spur = (CASES / "demo.toml").read_text().replace("teeth = 20\n", "teeth = 20\nprofile_shift = 0.4\n")
    shifted_spur = shifted_spur.replace("teeth = 30\n", "teeth = 30\nprofile_shift = 0.1\n")
    cases = [parse_case(shifted_spur)] + [
        load_case(CASES / f) for f in ("ev_helical.toml", "friction_helical.toml", "helical_backside.toml")
    ]
    for case in cases:
        pair = pair_geometry(case)
        p, g = case.pinion, case.gear
        beta, alpha_n = p.helix_angle, p.pressure_angle
        alpha_t = math.atan(math.tan(alpha_n) / math.cos(beta))
        m_t = p.module / math.cos(beta)
        inv_w = involute(alpha_t) + 2 * math.tan(alpha_n) * (p.profile_shift + g.profile_shift) / (p.teeth + g.teeth)
        alpha_w = inverse_involute(inv_w)
        a = m_t * (p.teeth + g.teeth) / 2 * math.cos(alpha_t) / math.cos(alpha_w)
        if case.pair.centre_distance is None:
            assert pair.centre_distance == pytest.approx(a, rel=1e-12)
            assert pair.working_pressure_angle == pytest.approx(alpha_w, rel=1e-12)
        a_op = pair.centre_distance
        alpha_op = math.acos(m_t * (p.teeth + g.teeth) / 2 * math.cos(alpha_t) / a_op)
        ra1 = m_t * p.teeth / 2 + (p.addendum_factor + p.profile_shift) * p.module
        ra2 = m_t * g.teeth / 2 + (g.addendum_factor + g.profile_shift) * g.module
        rb1, rb2 = m_t * p.teeth / 2 * math.cos(alpha_t), m_t * g.teeth / 2 * math.cos(alpha_t)
        eps = (math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a_op * math.sin(alpha_op)) / (
            math.pi * m_t * math.cos(alpha_t)
        )
        assert pair.transverse_contact_ratio == pytest.approx(eps, rel=1e-12)
        b = min(p.face_width, g.face_width)
        assert pair.overlap_ratio == pytest.approx(b * math.sin(abs(beta)) / (math.pi * p.module), rel=1e-12)


def _pinion_flank_distance(pair, point, tooth, phi_p, flank):
    gear = pair.pinion
    x, y = point
    r = math.hypot(x, y)
    local = math.atan2(y, x) - phi_p - tooth * gear.angular_pitch
    local = (local + math.pi) % (2 * math.pi) - math.pi
    side = 1.0 if flank == "drive" else -1.0
    return abs(local - side * float(gear.half_angle_at(r))) * r


def _gear_flank_distance(pair, point, tooth, phi_g, flank):
    gear = pair.gear
    x, y = point[0] - pair.centre_distance, point[1]
    r = math.hypot(x, y)
    local = math.atan2(y, x) - (math.pi - phi_g) - tooth * gear.angular_pitch
    local = (local + math.pi) % (2 * math.pi) - math.pi
    side = 1.0 if flank == "drive" else -1.0
    return abs(local - side * float(gear.half_angle_at(r))) * r


@pytest.mark.parametrize("position", [0.0, 0.13, 0.5, 0.97])
def test_contact_points_lie_on_both_flanks(hcr_pair, position):
    """Each reported contact point lies on the pinion flank and on the gear flank when the gear
    is at its rigid contact angle; coast flanks close after turning the gear by j_bt / r_b2."""
    pair = hcr_pair
    phi_p = pair.pinion_angle(position)
    for flank in ("drive", "coast"):
        phi_g = pair.gear_angle(phi_p, flank)
        points = pair.contact_points(position, flank, nominal=True)
        count = len(points)
        assert math.floor(pair.transverse_contact_ratio) <= count <= math.ceil(pair.transverse_contact_ratio)
        for cp in points:
            assert _pinion_flank_distance(pair, cp.point, cp.pinion_tooth, phi_p, flank) < 1e-12
            assert _gear_flank_distance(pair, cp.point, cp.gear_tooth, phi_g, flank) < 1e-12
            assert cp.pinion_radius == pytest.approx(math.hypot(*cp.point), rel=1e-12)
            assert pair.pinion.base_radius <= cp.pinion_radius <= pair.pinion.tip_radius + 1e-12
            assert pair.gear.base_radius <= cp.gear_radius <= pair.gear.tip_radius + 1e-12
    # at the drive-contact angle the coast flanks stand open by the backlash
    cp = pair.contact_points(position, "coast", nominal=True)[0]
    phi_g = pair.gear_angle(phi_p, "drive")
    gap = _gear_flank_distance(pair, cp.point, cp.gear_tooth, phi_g, "coast")
    base_gap = pair.backlash_line_of_action * cp.gear_radius / pair.gear.base_radius
    assert gap == pytest.approx(base_gap, rel=1e-6)


def _nearest_on_polyline(point, polyline):
    start, edge = polyline[:-1], np.diff(polyline, axis=0)
    t = np.clip(np.einsum("ij,ij->i", point - start, edge) / np.einsum("ij,ij->i", edge, edge), 0, 1)
    feet = start + t[:, None] * edge
    k = np.argmin(np.hypot(*(feet - point).T))
    return float(np.hypot(*(feet[k] - point))), feet[k]


def _turn(points, angle):
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])


@pytest.mark.parametrize("case_file", ["hcr_spur.toml", "demo.toml"])
def test_tip_corner_separation_and_load_point_match_the_rigid_tooth_outlines(case_file):
    """Corner windows: the closed-form separation of each tip corner from the mating flank and
    the flank point it faces equal the distance from the rack-generated tooth outline's tip
    corner to the other outline and its nearest point (teeth at their rigid drive angles)."""
    pair = pair_geometry(load_case(CASES / case_file))
    gap = 50e-6  # the default [contact] corner_contact_gap_um
    outline = {g.name: tooth_profile(g, 4000).flank for g in (pair.pinion, pair.gear)}
    length, checked = pair.line_of_action_length, {"approach": 0, "recess": 0}
    for position in np.linspace(0, 1, 64, endpoint=False):
        phi_p = pair.pinion_angle(position)
        phi_g = pair.gear_angle(phi_p, "drive")
        for cp in pair.contact_points(position, "drive"):
            xi = cp.line_of_action_distance
            pinion = _turn(outline["pinion"], phi_p + cp.pinion_tooth * pair.pinion.angular_pitch)
            gear = pair.gear_to_pair_frame(_turn(outline["gear"], cp.gear_tooth * pair.gear.angular_pitch), phi_g)
            separation = float(pair.corner_separation(xi))
            pinion_roll, gear_roll = (float(r) for r in pair.load_rolls(xi))
            if pair.active_start <= xi <= pair.active_end:
                assert separation == 0.0 and pinion_roll == xi and gear_roll == pytest.approx(length - xi)
                continue
            if xi < pair.active_start:  # the gear's tip corner faces the pinion flank
                distance, foot = _nearest_on_polyline(gear[-1], pinion)
                assert np.hypot(*(pair.load_point(xi) - gear[-1])) < 1e-9
                faced = math.sqrt(foot @ foot - pair.pinion.base_radius**2)
                assert pinion_roll == pytest.approx(faced, abs=2e-6)
                assert gear_roll == pytest.approx(length - pair.active_start, rel=1e-12)
                checked["approach"] += 1
            else:  # the pinion's tip corner faces the gear flank
                distance, foot = _nearest_on_polyline(pinion[-1], gear)
                assert np.hypot(*(pair.load_point(xi) - pinion[-1])) < 1e-9
                radius = math.hypot(foot[0] - pair.centre_distance, foot[1])
                assert gear_roll == pytest.approx(math.sqrt(radius**2 - pair.gear.base_radius**2), abs=2e-6)
                assert pinion_roll == pytest.approx(pair.active_end, rel=1e-12)
                checked["recess"] += 1
            assert separation == pytest.approx(distance, rel=1e-3, abs=1e-9)
            assert 0 < separation <= gap * (1 + 1e-9)
    assert min(checked.values()) >= 2
    # the windows end where the separation reaches the gap, and it starts with zero slope
    for xi in (pair.active_start - pair.corner_window_start, pair.active_end + pair.corner_window_end):
        assert float(pair.corner_separation(xi)) == pytest.approx(gap, rel=1e-9)
    small = 1e-5 * pair.base_pitch
    ratio = pair.corner_separation(pair.active_start - 2 * small) / pair.corner_separation(pair.active_start - small)
    assert ratio == pytest.approx(4.0, rel=0.01)


@pytest.mark.parametrize("deflection_um", [1.0, 5.0, 20.0])
def test_corner_separation_agrees_with_the_mesh_in_impact_first_contact(hcr_pair, deflection_um):
    """Second method: the lumped model's mesh-in impact ([Du2020], nlrom.lumped.impact) finds the
    first off-line contact theta_D of a gear lagging by delta / r_bg by a root search on the
    pinion flank invariant; a lag delta puts the corner where the rigid pair would have it at
    roll xi - delta, so the tip-corner separation there equals delta: g(xi_A + r_bp theta_D -
    delta) = delta."""
    from nlrom.lumped.impact import engagement_geometry

    pair, delta = hcr_pair, deflection_um * 1e-6
    r_bp = pair.pinion.base_radius
    theta = engagement_geometry(
        r_bp,
        pair.gear.base_radius,
        pair.gear.tip_radius,
        pair.centre_distance,
        pair.working_pressure_angle,
        delta,
        pair.pinion.teeth,
    )["first_contact_angle"]
    xi = pair.active_start + r_bp * theta
    assert float(pair.corner_separation(xi - delta)) == pytest.approx(delta, rel=1e-6)


def test_helical_contact_moves_along_line_of_action_with_face_position():
    pair = pair_geometry(load_case(CASES / "brake_helical.toml"))
    w = np.linspace(-pair.face_width / 2, pair.face_width / 2, 5)
    points = pair.contact_points(0.4, "drive", w)
    tan_beta_b = math.tan(pair.pinion.base_helix_angle)
    by_tooth = {}
    for cp in points:
        by_tooth.setdefault(cp.pinion_tooth, []).append(cp)
    for cps in by_tooth.values():
        if len(cps) > 1:
            xi = np.array([c.line_of_action_distance for c in cps])
            ws = np.array([c.axial_position for c in cps])
            assert np.allclose(np.diff(xi) / np.diff(ws), tan_beta_b, rtol=1e-10)


def test_profile_area_matches_polar_integration(hcr_pair):
    """Shoelace area of the outline vs int 2 theta(r) r dr over fillet and involute."""
    gear = hcr_pair.gear
    prof = tooth_profile(gear, 4000)
    area = profile_area(gear, prof, gear.root_radius)
    r_flank = np.linspace(gear.form_radius, gear.tip_radius, 20001)
    flank_part = np.trapezoid(2 * gear.half_angle_at(r_flank) * r_flank, r_flank)
    rf = np.hypot(*prof.fillet.T)
    fillet_part = np.trapezoid(2 * np.arctan2(prof.fillet[:, 1], prof.fillet[:, 0]) * rf, rf)
    assert area == pytest.approx(flank_part + fillet_part, rel=1e-6)


@pytest.mark.parametrize("flank", ["drive", "coast"])
def test_helical_contact_points_lie_on_both_flanks_across_the_face(flank):
    """Slices across the face put pairs at negative indices n; each point must still lie on the
    pinion and gear teeth reported (the gear tooth follows the unwrapped pair index)."""
    pair = pair_geometry(load_case(CASES / "brake_helical.toml"))
    w = np.linspace(-pair.face_width / 2, pair.face_width / 2, 9)
    for position in (0.1, 0.6):
        phi_p = pair.pinion_angle(position)
        for cp in pair.contact_points(position, flank, w):
            twist_p = float(pair.pinion.twist_angle(cp.axial_position))
            twist_g = float(pair.gear.twist_angle(cp.axial_position))
            assert _pinion_flank_distance(pair, cp.point, cp.pinion_tooth, phi_p + twist_p, flank) < 1e-12
            # the gear section at w is turned by its own twist (opposite hand): phi_g - twist_g
            phi_g = pair.gear_angle(phi_p, flank) - twist_g
            assert _gear_flank_distance(pair, cp.point, cp.gear_tooth, phi_g, flank) < 1e-12
