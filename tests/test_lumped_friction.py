"""[Friction-5DOF]'s 5-DOF model: tooth friction (Buckingham mu(V), friction arms, reversal at the
pitch point, single/double contact) and the STE excitation.

Independent values: the pitch point's distance from T1, r_bp tan(alpha_w); the single-contact
share of the cycle 2 - eps_alpha; power balance of the friction moments, M_p Omega_p + M_g
Omega_g = -sum share mu N |V| <= 0; the energy balance of the undamped 5-DOF system,
dE/dt = -Q_f x' with Q_f evaluated by the numpy twin.
Measured (friction_helical, eps_alpha 1.602): reversal between s_p = 21.0478 and 21.0484 mm
against r_bp tan(alpha_w) = 21.0483 mm. Energy balance: mismatch / friction work (sum |P| dt)
= 5.0e-3, 2.5e-3, 1.1e-3, 5.0e-4 at 256, 512, 1024, 2048 steps per mesh period: first order,
from the friction's jumps in time (pair entry and exit, pitch point) inside RK4 steps.
"""

import math

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.engine import python_twin
from nlrom.geometry import pair_geometry
from nlrom.lumped import kernels as K
from nlrom.lumped.friction import (
    buckingham,
    friction_generalised_force,
    friction_moments,
    nondimensional_parameters,
    pair_contacts,
    with_friction,
)
from nlrom.lumped.model import helical_pair_model, simulate


@pytest.fixture(scope="module")
def friction_case():
    return load_case(CASES / "friction_helical.toml")


def test_friction_5dof_case_parameters(friction_case):
    model = helical_pair_model(friction_case)
    groups = nondimensional_parameters(model)
    assert groups["mean_load_ratio"] == pytest.approx(0.05, rel=1e-12)
    assert groups["stiffness_fluctuation"] == pytest.approx(0.2, rel=1e-12)
    assert groups["static_error_amplitude_ratio"] == pytest.approx(0.1, rel=1e-12)
    assert model.friction_scale == 1.0 and model.half_backlash == pytest.approx(100e-6)


def test_friction_reverses_at_the_pitch_point_and_contact_zones(friction_case):
    pair = pair_geometry(friction_case)
    model = helical_pair_model(friction_case)
    pitch = model.pinion_base_radius * math.tan(pair.working_pressure_angle)
    speed = 150.0
    taus = np.linspace(0, 1, 20001)[:-1]
    lead = [max(pair_contacts(model, t, speed), key=lambda r: r["s_p"] if r["pair"] == 0 else -1) for t in taus]
    s = np.array([r["s_p"] for r in lead])
    eta = np.array([r["eta"] for r in lead])
    flip = np.nonzero(np.diff(eta) != 0)[0]
    assert len(flip) == 1 and eta[flip[0]] == -1 and eta[flip[0] + 1] == 1
    assert s[flip[0]] <= pitch <= s[flip[0] + 1]
    # the sliding speed is zero there and Buckingham's mu(0) = 0.05 (the force jumps, -mu N to +mu N)
    assert abs(lead[flip[0]]["sliding_speed"]) < speed * model.base_pitch * 1e-4 * 2
    assert buckingham(0.0) == pytest.approx(0.05)
    # single-pair share of the cycle = 2 - eps_alpha
    single = np.mean([len(pair_contacts(model, t, speed)) == 1 for t in taus])
    assert single == pytest.approx(2 - pair.transverse_contact_ratio, abs=1e-4)
    # friction always takes power out of the rotations
    for t in taus[::500]:
        m_p, m_g = friction_moments(model, t, speed, 1000.0)
        omega_g = speed * model.pinion_base_radius / model.gear_base_radius
        loss = sum(r["share"] * r["mu"] * 1000.0 * abs(r["sliding_speed"]) for r in pair_contacts(model, t, speed))
        assert m_p * speed + m_g * omega_g == pytest.approx(-loss, rel=1e-12)


def test_kernel_friction_matches_numpy_twin(friction_case):
    model = helical_pair_model(friction_case)
    speed = 150.0
    params = model.parameter_vector(speed, 0.0)
    twin = python_twin(K.friction_factor)
    for tau in np.linspace(0.001, 0.999, 37):
        t = tau * 2 * math.pi / (model.pinion_teeth * speed)
        expected = friction_generalised_force(model, tau, speed, 1.0)
        assert K.friction_factor(t, params) == pytest.approx(expected, rel=1e-9, abs=1e-15)
        assert twin(t, params) == K.friction_factor(t, params)
    a = simulate(model, 2e-4, 2e-6, speed_start=speed, engine="numba")
    b = simulate(model, 2e-4, 2e-6, speed_start=speed, engine="python")
    assert np.allclose(a.state, b.state, rtol=1e-12, atol=1e-18)


def test_zero_friction_reduces_to_the_frictionless_model(friction_case):
    """Friction scale 0 is the frictionless model bit for bit; a small scale moves it
    proportionally (first order in mu)."""
    model = helical_pair_model(friction_case)
    pair = pair_geometry(friction_case)
    plain = model.with_changes(friction_scale=0.0)
    bare = with_friction(
        model.with_changes(friction_scale=0.0, contact_ratio=0.0),
        pair,
        friction_scale=0.0,
        static_error_amplitude=model.static_error_amplitude,
    )
    speed = 300.0
    runs = [simulate(m, 3e-3, 2e-6, speed_start=speed) for m in (plain, bare)]
    assert np.array_equal(runs[0].state, runs[1].state)
    small = [
        simulate(model.with_changes(friction_scale=f), 3e-3, 2e-6, speed_start=speed).dte - runs[0].dte
        for f in (1e-3, 2e-3)
    ]
    assert np.max(np.abs(small[1] - 2 * small[0])) < 1e-3 * np.max(np.abs(small[1]))
    assert np.max(np.abs(small[0])) > 0


def test_energy_balance_with_friction(friction_case):
    """No damping, constant stiffness, no STE, teeth always in contact: the energy
    E = kinetic + bearing + mesh strain energy - F_load x changes only by the friction's work,
    dE/dt = -Q_f x', Q_f = F sum share mu eta (g_p s_p + g_g s_g)."""
    base = helical_pair_model(friction_case)
    k = base.drive_stiffness.constant()
    model = base.with_changes(
        mesh_damping_ratio=0.0,
        bearing_damping_ratio=0.0,
        drive_stiffness=k,
        back_stiffness=k,
        static_error_amplitude=0.0,
        friction_scale=5.0,
        half_backlash=1e-6,
    )
    speed = 300.0
    f_mesh = model.pinion_teeth * speed / (2 * math.pi)
    errors = []
    for steps in (256, 1024):
        error, scale = _energy_mismatch(model, k, speed, f_mesh, steps)
        errors.append(error / scale)
    assert errors[1] < 2e-3
    assert errors[0] / errors[1] > 3  # first order: the mismatch is discretisation, not physics


def _energy_mismatch(model, k, speed, f_mesh, steps):
    dt = 1 / f_mesh / steps
    state0 = model.static_state()
    state0[4] += 2e-6  # a torsional kick; the load keeps the teeth closed
    run = simulate(model, 10 / f_mesh, dt, speed_start=speed, state0=state0)
    assert np.all(run.mode == 1)
    s = run.state
    cb, sb = math.cos(model.base_helix_angle), math.sin(model.base_helix_angle)
    lam = cb * (s[:, 0] - s[:, 2] + s[:, 4]) + sb * (s[:, 1] - s[:, 3])
    force = k.mean * (lam - model.half_backlash)
    me = model.equivalent_mass
    energy = (
        0.5 * model.pinion_mass * (s[:, 5] ** 2 + s[:, 6] ** 2)
        + 0.5 * model.gear_mass * (s[:, 7] ** 2 + s[:, 8] ** 2)
        + 0.5 * me * s[:, 9] ** 2
        + 0.5
        * (
            model.pinion_radial_stiffness * s[:, 0] ** 2
            + model.pinion_axial_stiffness * s[:, 1] ** 2
            + model.gear_radial_stiffness * s[:, 2] ** 2
            + model.gear_axial_stiffness * s[:, 3] ** 2
        )
        + 0.5 * k.mean * (lam - model.half_backlash) ** 2
        - model.load_force() * s[:, 4]
    )
    tau = model.pinion_teeth * speed * run.time / (2 * math.pi)
    q_f = np.array([friction_generalised_force(model, t, speed, f) for t, f in zip(tau, force)])
    power = -q_f * s[:, 9]
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * dt)])
    scale = np.sum(np.abs(power)) * dt
    assert scale > 1e-3 * np.ptp(energy)
    return float(np.max(np.abs(energy - energy[0] - work))), float(scale)


def test_five_dof_sweep_chaotic_and_periodic_with_lyapunov_sign(friction_case):
    """[Friction-5DOF]'s 5-DOF model (k_k 0.2, f_m 0.05, f_aT 0.1, friction): chaos at Omega_h = 1.5
    (every Poincare sample distinct, exponent > 0; the paper reports chaos from 1.415) and
    period-1 at 2.0 (one point, exponent < 0). Measured: +283 1/s, 40 points; -9.7 1/s, 1
    point."""
    from nlrom.lumped.nonlinear import PairSystem, lyapunov_sweep

    system = PairSystem.of(helical_pair_model(friction_case))
    out = lyapunov_sweep(system, [1.5, 2.0], intervals=300, sample_periods=40, workers=2)
    assert out["distinct_points"][0] == 40 and out["largest_exponent"][0] > 50
    assert out["distinct_points"][1] == 1 and out["largest_exponent"][1] < 0


def test_five_dof_cli_bifurcation(capsys):
    import json

    from nlrom.cli import main

    argv = [
        "lumped",
        str(CASES / "friction_helical.toml"),
        "--study",
        "bifurcation",
        "--model",
        "6dof",
        "--omega",
        "1.5:2.0:2",
        "--json",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["distinct_points"] == [60, 1] and out["model"] == "6dof"
