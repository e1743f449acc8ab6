"""6-DOF helical pair: linear limit, solve_ivp reference, numba vs python twin, statics.

Measured (2-core laptop, this commit): natural frequencies from free vibration within 0.003 %
of the 6-DOF eigenvalues; kernel vs solve_ivp (DOP853, rtol 1e-9, events at +-b) 1.3e-7 relative
over 10 ms at 12000 rpm with 119 gap-edge crossings (this test runs 5 ms); numba vs twin 0 to
1e-15 relative.
"""

import math

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.lumped.model import helical_pair_model, simulate
from nlrom.stiffness.series import MeshStiffness


@pytest.fixture(scope="module")
def backside_model():
    return helical_pair_model(load_case(CASES / "helical_backside.toml"))


def _spectral_peaks(signal, dt, count):
    """``count`` highest local maxima of the Hann-windowed power spectrum, with parabolic
    interpolation on log power (frequencies in Hz)."""
    n = len(signal)
    padded = 8 * n
    power = np.abs(np.fft.rfft(signal * np.hanning(n), padded)) ** 2
    freqs = np.fft.rfftfreq(padded, dt)
    log_p = np.log(power + 1e-300)
    interior = np.flatnonzero((power[1:-1] > power[:-2]) & (power[1:-1] > power[2:])) + 1
    best = interior[np.argsort(power[interior])[::-1][:count]]
    peaks = []
    for i in best:
        a, b, c = log_p[i - 1], log_p[i], log_p[i + 1]
        shift = 0.5 * (a - c) / (a - 2 * b + c)
        peaks.append(freqs[i] + shift * (freqs[1] - freqs[0]))
    return np.sort(peaks)


def test_linear_limit_free_vibration_matches_6dof_eigenvalues(backside_model):
    """No backlash, constant stiffness, no damping: the spectrum of a free vibration of the
    reduced (relative-coordinate) integrator shows the 5 nonzero eigenfrequencies of the full
    6-DOF (M, K) to 0.5 %."""
    drive = MeshStiffness(backside_model.drive_stiffness.mean)
    model = backside_model.with_changes(
        half_backlash=0.0,
        drive_stiffness=drive,
        back_stiffness=drive,
        bearing_damping_ratio=0.0,
        mesh_damping_ratio=0.0,
    )
    expected = model.natural_frequencies()
    assert len(expected) == 5
    rng = np.random.default_rng(7)
    state0 = model.static_state()
    state0[:5] += rng.normal(scale=2e-6, size=5)
    dt = 1.0 / (40 * expected.max())
    result = simulate(model, 0.5, dt, speed_start=0.0, state0=state0)
    # the sum of the normalised coordinates carries every mode
    coordinates = [result.state[:, i] - result.state[:, i].mean() for i in range(5)]
    signal = sum(c / np.abs(c).max() for c in coordinates)
    found = _spectral_peaks(signal, dt, 5)
    print("free vibration", found, "eigenvalues", expected, "rel", found / expected - 1)
    np.testing.assert_allclose(found, expected, rtol=5e-3)


def test_kernel_matches_solve_ivp_with_contact_loss(backside_model):
    """[Backside-6DOF] pair at 12000 rpm rising at 500 rad/s^2, near the softened mesh resonance:
    repeated contact loss and back-side impacts. The kernel (RK4, dt = 1 us, edge location)
    against the full 6-DOF by DOP853 at rtol 1e-9 with events at lambda = +-b."""
    from nlrom.lumped.reference import solve_ivp_reference

    speed, alpha, duration = 12000 * math.pi / 30, 500.0, 0.005
    result = simulate(backside_model, duration, 1e-6, speed_start=speed, acceleration=alpha, record_every=10)
    assert result.events >= 20
    assert np.count_nonzero(result.mode == -1) > 0 and np.count_nonzero(result.mode == 0) > 0
    reference, events = solve_ivp_reference(
        backside_model,
        duration,
        result.state[0],
        result.time,
        speed_start=speed,
        acceleration=alpha,
        rtol=1e-9,
        max_step=1e-6,
    )
    assert len(events) == result.events
    error = np.max(np.abs(result.dte - reference)) / np.max(np.abs(reference))
    assert error < 1e-6


def test_numba_equals_python_twin(backside_model):
    speed = 12000 * math.pi / 30
    runs = [
        simulate(backside_model, 0.0015, 2e-6, speed_start=speed, acceleration=500.0, engine=engine)
        for engine in ("numba", "python")
    ]
    assert runs[0].events == runs[1].events >= 2
    np.testing.assert_array_equal(runs[0].mode, runs[1].mode)
    scale = np.abs(runs[1].state).max(axis=0)
    assert np.max(np.abs(runs[0].state - runs[1].state) / scale) < 1e-12
    force = [r.force_and_acceleration(engine) for r, engine in zip(runs, ("numba", "python"))]
    np.testing.assert_allclose(force[0][0], force[1][0], rtol=1e-12, atol=1e-9)


def test_static_equilibrium_is_kept(backside_model):
    """Constant stiffness at constant speed: the static state is an equilibrium, and its mesh
    force balances the load, F cos(beta_b) = T_p / R_p."""
    drive = MeshStiffness(backside_model.drive_stiffness.mean)
    model = backside_model.with_changes(drive_stiffness=drive, back_stiffness=drive)
    result = simulate(model, 0.002, 5e-6, speed_start=500.0)
    drift = np.abs(result.state - result.state[0]).max(axis=0)
    assert drift[:5].max() < 1e-15
    force, _ = result.force_and_acceleration()
    load = model.pinion_torque / model.pinion_base_radius
    np.testing.assert_allclose(force * math.cos(model.base_helix_angle), load, rtol=1e-12)


def test_inertial_load_of_a_run_up(backside_model):
    """Rigid-body check of the relative coordinate: during a run-up the mean mesh force
    carries the torque that accelerates the gear, I_g alpha R_p / R_g (on the base circle)."""
    alpha = 500.0
    extra = backside_model.load_force(alpha) - backside_model.load_force(0.0)
    gear_acceleration = alpha * backside_model.pinion_base_radius / backside_model.gear_base_radius
    assert extra * backside_model.gear_base_radius == pytest.approx(
        backside_model.gear_inertia * gear_acceleration, rel=1e-12
    )


def test_rotations_reproduce_relative_coordinate(backside_model):
    """theta_p, theta_g from x: R_p theta_p - R_g theta_g = x and no rigid-body momentum."""
    th_p, th_g = backside_model.rotations(3e-5)
    m = backside_model
    assert m.pinion_base_radius * th_p - m.gear_base_radius * th_g == pytest.approx(3e-5, rel=1e-12)
    assert m.gear_base_radius * m.pinion_inertia * th_p + m.pinion_base_radius * m.gear_inertia * th_g == pytest.approx(
        0.0, abs=1e-18
    )
