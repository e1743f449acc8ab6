"""Mesh-in impact ([Du2020]): engagement geometry against an independent Cartesian
construction, the pulse's mesh harmonics against the frequency response of the linearised
6-DOF system, and the excitation switch.

Measured (ev_helical, 100 N m): first contact 1.355 deg of pinion rotation before the rigid
engagement point, impact 1.372 deg = 8.38 % of the mesh period ([Du2020]: 3 to 8.4 %), v_s /
omega_p = 0.593 mm; the explicit-curve construction agrees to 1e-9 relative. Impact-only run
at 7000 rpm (no contact loss): DTE harmonics 1..20 of the mesh frequency within 0.46 % (complex
error) of H(n omega_m) F_n.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from conftest import CASES
from nlrom.case import load_case
from nlrom.geometry import pair_geometry
from nlrom.lumped.impact import mesh_in_impact, with_excitation
from nlrom.lumped.model import helical_pair_model, simulate


def _cartesian_first_contact(r_bp, r_bg, r_ag, a, aw, xi_e, deflection):
    """Pinion drive flank as the explicit involute curve P(s) = r_bp [cos(sg) - s sin(sg),
    sin(sg) + s cos(sg)], sg = sg0 - s, turned by theta_p; gear tip corner = E turned about O_g
    by -u theta_p + delta / r_bg. First contact: the tip corner's polar angle equals that of
    the flank point at the same radius."""
    u = r_bp / r_bg
    t1 = np.array([r_bp * math.cos(aw), -r_bp * math.sin(aw)])
    d = np.array([math.sin(aw), math.cos(aw)])
    e = t1 + xi_e * d
    sg0 = -aw + xi_e / r_bp

    def flank(s, theta):
        sg = sg0 - s + theta
        return r_bp * np.array([math.cos(sg) + s * -math.sin(sg), math.sin(sg) + s * math.cos(sg)])

    def tip(theta):
        angle = -u * theta + deflection / r_bg
        c, sn = math.cos(angle), math.sin(angle)
        rel = e - np.array([a, 0.0])
        return np.array([a, 0.0]) + np.array([c * rel[0] - sn * rel[1], sn * rel[0] + c * rel[1]])

    def mismatch(theta):
        p = tip(theta)
        s = math.sqrt((p @ p) / r_bp**2 - 1)
        q = flank(s, theta)
        return math.atan2(q[1], q[0]) - math.atan2(p[1], p[0])

    thetas = np.linspace(-0.1, 0.0, 2001)
    values = [mismatch(t) for t in thetas]
    i = max(k for k in range(len(values) - 1) if np.sign(values[k]) != np.sign(values[k + 1]))
    theta_d = brentq(mismatch, thetas[i], thetas[i + 1], xtol=1e-16)
    p = tip(theta_d)
    s = math.sqrt((p @ p) / r_bp**2 - 1)
    sg = sg0 - s + theta_d
    normal = np.array([-math.sin(sg), math.cos(sg)])  # along the generating line
    v_pinion = np.array([-p[1], p[0]])  # omega_p = 1, counter-clockwise
    rel = p - np.array([a, 0.0])
    v_gear = -u * np.array([-rel[1], rel[0]])  # omega_g = -u
    normal_angle = math.atan2(normal[1], normal[0]) - math.atan2(d[1], d[0])
    return theta_d, p, float((v_pinion - v_gear) @ normal), normal_angle


def test_engagement_geometry_matches_cartesian_construction():
    case = load_case(CASES / "ev_helical.toml")
    pair = pair_geometry(case)
    model = helical_pair_model(case, torque=100.0, pair=pair)
    impact = mesh_in_impact(model, case, pair)
    theta_d, point, v_s, normal_angle = _cartesian_first_contact(
        model.pinion_base_radius,
        model.gear_base_radius,
        pair.gear.tip_radius,
        pair.centre_distance,
        pair.working_pressure_angle,
        pair.active_start,
        impact.deflection,
    )
    assert impact.first_contact_angle == pytest.approx(theta_d, rel=1e-9)
    assert np.allclose(impact.first_contact_point, point, rtol=0, atol=1e-12)
    assert impact.velocity_per_speed == pytest.approx(v_s, rel=1e-7)
    assert impact.normal_angle == pytest.approx(normal_angle, abs=1e-9)
    end = impact.deflection / model.pinion_base_radius
    assert impact.duration_angle == pytest.approx(end - theta_d, rel=1e-9)
    assert impact.duration_fraction == pytest.approx(22 * (end - theta_d) / (2 * math.pi), rel=1e-12)
    # off-line contact: D lies outside the line of action, before E, and the approach is positive
    assert theta_d < 0 and v_s > 0 and abs(normal_angle) > 0


def test_impact_duration_grows_with_load_at_a_diminishing_rate():
    """[Du2020]: Delta t rises with the load, the rise slowing down (Delta tau ~ sqrt(delta))."""
    case = load_case(CASES / "ev_helical.toml")
    fractions = [
        mesh_in_impact(helical_pair_model(case, torque=t), case).duration_fraction for t in (40.0, 80.0, 120.0, 160.0)
    ]
    steps = np.diff(fractions)
    assert np.all(steps > 0) and np.all(np.diff(steps) < 0)
    # the force scales with the pinion speed
    impact = mesh_in_impact(helical_pair_model(case, torque=100.0), case)
    assert impact.force(2000.0) == pytest.approx(2 * impact.force(1000.0), rel=1e-12)


def _steady(model, speed, periods=64, settle=400, steps=128):
    f_mesh = model.pinion_teeth * speed / (2 * math.pi)
    dt = 1 / f_mesh / steps
    first = simulate(model, settle / f_mesh, dt, speed_start=speed, record_every=settle * steps)
    second = simulate(
        model,
        periods / f_mesh,
        dt,
        speed_start=speed,
        state0=first.state[-1],
        phase_start=model.pinion_teeth * speed * settle / f_mesh,
    )
    return first.events + second.events, second


def test_impact_only_harmonics_match_linear_frequency_response():
    """Impact only (mean stiffness): with the teeth in contact the system is linear, so the
    DTE harmonic n of the mesh frequency is H(n omega_m) F_s c_n, with the sawtooth's Fourier
    coefficient c_n = 1/(i w) + (1 - exp(-i w Dtau)) / (Dtau w^2), w = 2 pi n, and H the
    frequency response of lambda = a.q to the transverse tooth force f = [-1, 0, -R_p, 1, 0,
    R_g] from (K - w^2 M + i w C). Stiffness only gives (almost) nothing above 3 f_m in
    comparison ([Du2020] Fig. 8): acceleration energy in 10..20 f_m vs 1..3 f_m."""
    case = load_case(CASES / "ev_helical.toml")
    base = helical_pair_model(case, torque=100.0)
    model = with_excitation(base, case, "impact")
    speed = 7000 * math.pi / 30
    events, run = _steady(model, speed)
    assert events == 0
    spectrum = np.fft.rfft(run.dte[:-1]) / (len(run.dte) - 1)
    mass, stiffness, damping = model.matrices_6dof()
    a = model.mesh_vector()
    f = np.array([-1.0, 0.0, -model.pinion_base_radius, 1.0, 0.0, model.gear_base_radius])
    f_mesh = model.pinion_teeth * speed / (2 * math.pi)
    fraction = model.impact_fraction
    errors = []
    for n in range(1, 21):
        w = 2 * math.pi * n
        c_n = 1 / (1j * w) + (1 - np.exp(-1j * w * fraction)) / (fraction * w * w)
        omega = 2 * math.pi * n * f_mesh
        h = a @ np.linalg.solve(stiffness - omega**2 * mass + 1j * omega * damping, f)
        predicted = h * model.impact_force_per_speed * speed * c_n
        errors.append(abs(spectrum[64 * n] - predicted) / abs(predicted))
    assert max(errors) < 0.006

    def band_ratio(result):
        lam = np.fft.rfft(result.dte[:-1])
        n = np.arange(len(lam)) / 64
        acc = np.abs(lam) * n**2
        high = np.sum(acc[(n >= 10) & (n <= 20) & (n % 1 == 0)] ** 2)
        low = np.sum(acc[(n >= 1) & (n <= 3) & (n % 1 == 0)] ** 2)
        return high / low

    _, stiffness_run = _steady(with_excitation(base, case, "stiffness"), speed)
    assert band_ratio(run) > 1e3 * band_ratio(stiffness_run)


def test_excitation_switch(tmp_path):
    case = load_case(CASES / "ev_helical.toml")
    assert case.lumped.excitation == "stiffness"
    base = helical_pair_model(case, torque=100.0)
    assert base.impact_force_per_speed == 0
    impact = mesh_in_impact(base, case)
    text = (CASES / "ev_helical.toml").read_text()
    for name in ("impact", "combined"):
        (tmp_path / f"{name}.toml").write_text(text.replace('excitation = "stiffness"', f'excitation = "{name}"'))
        model = helical_pair_model(load_case(tmp_path / f"{name}.toml"), torque=100.0)
        assert model.impact_force_per_speed == pytest.approx(impact.force_per_speed)
        assert (model.drive_stiffness.harmonics == 0) == (name == "impact")
    (tmp_path / "bad.toml").write_text(text.replace('excitation = "stiffness"', 'excitation = "both"'))
    from nlrom.errors import NlromInputError

    with pytest.raises(NlromInputError, match="excitation"):
        load_case(tmp_path / "bad.toml")


def test_impact_kernel_matches_python_twin():
    """The numba kernels with the impact pulse and the interpreted twin agree to round-off."""
    case = load_case(CASES / "ev_helical.toml")
    model = with_excitation(helical_pair_model(case, torque=100.0), case, "combined")
    speed = 9000 * math.pi / 30
    a = simulate(model, 3e-4, 2e-6, speed_start=speed, engine="numba")
    b = simulate(model, 3e-4, 2e-6, speed_start=speed, engine="python")
    assert np.allclose(a.state, b.state, rtol=1e-13, atol=1e-20)
    fa, aa = a.force_and_acceleration("numba")
    fb, ab = b.force_and_acceleration("python")
    assert np.allclose(aa, ab, rtol=1e-12, atol=1e-9)
    assert np.ptp(a.dte) > 0
