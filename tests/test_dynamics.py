"""NL-ROM stepper: twin equality, energy conservation, restitution law, static limit, run file."""
import math

import h5py
import numpy as np
import pytest

from nlrom.case import NlromInputError, load_case
from nlrom.dynamics.operators import gear_brake_torque, stepper_operators
from nlrom.dynamics.run import Manoeuvre, simulate, static_state
from nlrom.dynamics.stepper import modal_energy, run_steps
from nlrom.post.dte import report
from nlrom.reduction.rom import build_rom

from conftest import CASES

POSITIONS = 8


@pytest.fixture(scope="module")
def demo():
    case = load_case(CASES / "demo.toml")
    return case, build_rom(case, POSITIONS, "meshes")


def _run(ops, steps, rpm, advance=True, unilateral=True, dense=False, restitution=0.6, state=None, brake=None,
         acceleration=None):
    n, s2, N = ops.eigenvalues.shape[1], ops.slots, ops.positions
    positions = (np.arange(steps) % N if advance else np.zeros(steps)).astype(np.int64)
    dt = np.full(steps, 2 * math.pi / (20 * N) / (rpm * math.pi / 30))
    u, active = static_state(ops, 0) if state is None else state
    u, v = u.copy(), np.zeros(n)
    a = np.zeros(n) if acceleration is None else acceleration.copy()
    out = [np.zeros(steps), np.zeros((steps, s2)), np.zeros((steps, s2), dtype=bool), np.zeros(steps, dtype=np.int64)]
    kernel = run_steps.py_func if dense else run_steps
    loss = kernel(positions, dt, np.zeros(steps), ops.eigenvalues, ops.modal_damping, ops.slot_vectors,
                  ops.slot_stiffness, ops.slot_damping, ops.slot_gap, ops.slot_exists, ops.brake, ops.inertia_pinion,
                  ops.inertia_gear, ops.transfer, ops.transfer_displacement, ops.dte_row,
                  gear_brake_torque(ops) if brake is None else brake, ops.gear_ratio, restitution, advance,
                  unilateral, dense, u, v, a, active.copy(), *out)
    return out, loss, (u, v, a)


def test_numba_kernel_equals_the_dense_numpy_twin(demo):
    case, rom = demo
    ops = stepper_operators(rom, 20.0, (0.0, case.dynamics.rayleigh_stiffness), 0.03)
    fast, _, _ = _run(ops, 10 * POSITIONS, 1000.0)
    twin, _, _ = _run(ops, 10 * POSITIONS, 1000.0, dense=True)
    assert np.abs(fast[0] - twin[0]).max() < 1e-9 * np.abs(twin[0]).max()
    assert np.array_equal(fast[2], twin[2])


def test_undamped_linear_fixed_position_conserves_energy(demo):
    case, rom = demo
    ops = stepper_operators(rom, 20.0)
    u0 = np.zeros(ops.eigenvalues.shape[1])
    u0[np.argsort(ops.eigenvalues[0])[1:4]] = 1e-6  # a few low modes displaced, no load
    active = ops.slot_exists[0].copy()
    active[ops.slots // 2:] = False  # drive contacts as linear springs (coast ones stand open)
    k = ops.slot_stiffness[0] * active
    start = modal_energy(ops.eigenvalues[0], ops.slot_vectors[0], k, u0, np.zeros_like(u0))
    consistent = -(ops.eigenvalues[0] * u0 + ops.slot_vectors[0] @ (k * (ops.slot_vectors[0].T @ u0)))
    _, _, (u, v, a) = _run(ops, 100_000, 1000.0, advance=False, unilateral=False, state=(u0, active), brake=0.0,
                           acceleration=consistent)
    end = modal_energy(ops.eigenvalues[0], ops.slot_vectors[0], k, u, v)
    assert abs(end / start - 1) < 1e-10


def test_two_mass_impact_follows_the_restitution_law():
    """Two point masses (one DoF each) closing on one contact: after the impact the relative
    velocity is -e v, the momentum is kept and the energy lost is m_r (1 - e^2) v^2 / 2."""
    m_p, m_g, e, v0 = 2.0, 3.0, 0.56, 0.4
    phi = np.diag([1 / math.sqrt(m_p), 1 / math.sqrt(m_g)])  # mass-normalised modes of diag(m_p, m_g)
    slot = (phi.T @ np.array([1.0, 1.0])).reshape(1, 2, 1)
    zeros = np.zeros((1, 2))
    u = np.array([0.0, 0.0])
    v = np.linalg.solve(phi, np.array([-v0, 0.0]))  # pinion coordinate moving towards the gear's
    a = np.zeros(2)
    active = np.zeros(1, dtype=bool)
    out = [np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1), dtype=bool), np.zeros(1, dtype=np.int64)]
    run_steps(np.zeros(1, dtype=np.int64), np.array([1e-6]), np.zeros(1), zeros, zeros, slot, np.full((1, 1), 1e3),
              np.zeros((1, 1)), np.zeros(1), np.ones((1, 1), dtype=bool), zeros, zeros, zeros, np.eye(2)[None],
              np.eye(2)[None], zeros, 0.0, 1.0, e, False, True, False, u, v, a, active, *out)
    assert out[3][0] == 1
    before = np.array([-v0, 0.0])
    after = phi @ v
    approach = lambda vel: -(vel[0] + vel[1])  # compression rate of the contact
    assert approach(after) == pytest.approx(-e * approach(before), rel=1e-12)
    # slot coordinates point into each body: along the line from pinion to gear the pinion moves
    # by -q_p and the gear by +q_g, so the momentum is -m_p q_p' + m_g q_g'
    momentum = lambda vel: -m_p * vel[0] + m_g * vel[1]
    assert momentum(after) == pytest.approx(momentum(before), rel=1e-12)
    reduced = m_p * m_g / (m_p + m_g)
    lost = 0.5 * (m_p * before[0] ** 2 + m_g * before[1] ** 2) - 0.5 * (m_p * after[0] ** 2 + m_g * after[1] ** 2)
    assert lost == pytest.approx(0.5 * reduced * (1 - e ** 2) * v0 ** 2, rel=1e-12)


def test_constant_low_speed_mean_dte_equals_the_ltca_ste(demo):
    case, rom = demo
    ops = stepper_operators(rom, 20.0, (0.0, case.dynamics.rayleigh_stiffness), 0.03)
    out, loss, _ = _run(ops, 60 * POSITIONS, 500.0)
    settled = out[0][20 * POSITIONS:]
    assert loss == 0 and out[3].sum() == 0
    assert settled.mean() == pytest.approx(ops.ste.mean(), rel=0.01)


def test_run_file_checkpoint_resume_and_report(demo, tmp_path, monkeypatch):
    case, rom = demo
    manoeuvre = Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15)  # three pinion revolutions
    whole = simulate(case, rom, 20.0, tmp_path / "whole.h5", manoeuvre, progress=False)
    with pytest.raises(NlromInputError, match="--force"):
        simulate(case, rom, 20.0, whole, manoeuvre, progress=False)
    import nlrom.dynamics.run as run_module

    calls = {"n": 0}
    real_append = run_module._append

    def dying_append(f, data):
        real_append(f, data)
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt  # the run dies after two chunks
    monkeypatch.setattr(run_module, "_append", dying_append)
    target = tmp_path / "resumed.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate(case, rom, 20.0, target, manoeuvre, progress=False)
    partial = target.with_name(target.name + ".partial")
    assert partial.exists() and not target.exists()
    monkeypatch.setattr(run_module, "_append", real_append)
    simulate(case, rom, 20.0, target, manoeuvre, resume=True, progress=False)
    with h5py.File(whole) as a, h5py.File(target) as b:
        assert a.attrs["status"] == b.attrs["status"] == "complete"
        assert np.allclose(a["dte_m"][()], b["dte_m"][()], rtol=0, atol=1e-15)
    rep = report(target).summary()
    assert rep["torque_Nm"] == 20.0 and rep["speed_range_rpm"][0] >= 900
    assert rep["mesh_cycles"] == len(h5py.File(target)["dte_m"]) // POSITIONS
