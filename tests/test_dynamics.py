"""NL-ROM stepper: twin equality, energy conservation, restitution law and impact location,
static limit, resonance crossing, contact loss, run file with resume."""

import dataclasses
import math
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.dynamics.operators import (
    at_torque,
    linearised_stiffness,
    mesh_mode_frequencies,
    slot_profile_gaps,
    stepper_operators,
)
from nlrom.dynamics.run import Manoeuvre, run_operators, simulate, static_state, step_plan
from nlrom.contact.local import law_linearisation
from nlrom.dynamics.stepper import StepperState, integrate, modal_energy
from nlrom.post.dte import report
from nlrom.reduction.rom import build_rom

from conftest import CASES, make_unstable

POSITIONS = 8
RESOLVED_HZ = 20000.0


@pytest.fixture(scope="module")
def mesh_dir(tmp_path_factory):
    """One mesh and ROM cache for the module's ROMs (the demo meshes are built once)."""
    return tmp_path_factory.mktemp("meshes")


@pytest.fixture(scope="module")
def demo(mesh_dir):
    """The demo pair at 8 positions on the nominal path of contact (tip-corner contact off: the
    stepper's own checks; corner contact is checked at 32 positions, ``demo_rom_32``), with
    its stiffness table at every torque a test runs (2 to 60 N m)."""
    case = load_case(CASES / "demo.toml")
    contact = dataclasses.replace(case.contact, torques=(2.0, 5.0, 20.0, 60.0), corner_contact_gap=0.0)
    case = dataclasses.replace(case, name="demo_nominal", contact=contact)
    return case, build_rom(case, POSITIONS, mesh_dir)


def _operators(case, rom, torque=20.0, mesh_damping=0.03, resolved=RESOLVED_HZ, drive="torque"):
    return stepper_operators(
        rom,
        torque,
        (0.0, case.dynamics.rayleigh_stiffness),
        mesh_damping,
        resolved,
        slot_gaps=slot_profile_gaps(case, rom),
        pinion_drive=drive,
    )


def _constant_speed(ops, rpm, cycles, substeps, engine="numba", restitution=0.6):
    """Run ``cycles`` mesh cycles at constant speed from the static state of position 0."""
    u, active = static_state(ops, 0)
    state = StepperState.at_rest(u, active)
    steps = cycles * ops.positions * substeps
    dt = np.full(steps, 2 * math.pi / (20 * ops.positions * substeps) / (rpm * math.pi / 30))
    out, loss = integrate(ops, state, dt, substeps=substeps, restitution=restitution, engine=engine)
    return out, loss, state


def test_numba_kernel_equals_the_numpy_twin_through_contact_loss_and_impacts(demo_rom_32):
    """The python engine (the interpreted twin with dense Newmark solves) against the numba
    kernel (the column forces from the columns' Gram matrix); tip-corner pairs included: they enter open and close within their window."""
    case, rom = demo_rom_32
    ops = _operators(case, rom, torque=2.0, mesh_damping=0.01)
    rpm = 3 * mesh_mode_frequencies(ops).mean()  # primary resonance: contacts open and close
    fast, loss, _ = _constant_speed(ops, rpm, 12, 8)
    twin, twin_loss, _ = _constant_speed(ops, rpm, 12, 8, engine="python")
    assert fast["impacts"].sum() > 0 and loss > 0  # the comparison covers located impacts
    assert np.abs(fast["dte"] - twin["dte"]).max() < 1e-9 * np.abs(twin["dte"]).max()
    assert np.array_equal(fast["closed"], twin["closed"]) and loss == twin_loss
    assert fast["unconverged"].sum() == 0  # the spring laws converge through contact loss and impacts


def test_column_forces_of_a_step_equal_the_assembled_newmark_solve_and_the_lu_lapack():
    """A trial step's column forces from the columns' Gram matrix (:func:`_free_step`, then
    :func:`_solve_columns` in the columns alone), numba and twin, against the Newmark matrix
    assembled in full and solved by LAPACK (:func:`_dense_columns`): modal stiffnesses spanning
    13 decades, quasi-static modes with and without damping, a nearly free quasi-static mode under
    a large load (the pair's rotation above a band of 1e-3 Hz), closed and open springs, the mesh
    dashpot and a shaft dashpot. At the end state (:func:`_end_motion`) each spring column's force
    is its linear spring at the spring's compression there: without the iterative refinement the
    nearly free mode leaves more than REFINE_FRACTION of a step's law tolerance there, with the
    step's criterion less. The LU kernels (numba and twin) against LAPACK on a matrix that needs
    row swaps."""
    from nlrom.dynamics.stepper import (
        LAW_TOLERANCE, REFINE_FRACTION, Contacts, ModalSystem, Motion, _dense_columns, _end_motion, _free_step, _lu_factor,
        _lu_solve, _solve_columns, _step_work,
    )  # fmt: skip
    from nlrom.engine import python_twin

    rng = np.random.default_rng(7)
    n, s2, h = 60, 6, 2e-6
    lam = 10.0 ** rng.uniform(0, 13, n)
    lam[0] = 0.2  # a nearly free quasi-static mode (a rigid rotation above a band of 1e-3 Hz) under a large load
    dynamic = ((lam > 1.0) & (lam < 1e11)).astype(float)
    cdamp = np.where((rng.random(n) < 0.5) & (lam > 1.0), 1e-6 * lam, 0.0)
    shaft_rates = dynamic * rng.normal(size=(1, n))
    load = rng.normal(size=n)
    load[0] = 1e8
    system = ModalSystem(lam, cdamp, dynamic, load, dynamic * rng.normal(size=n), shaft_rates, np.array([3.0]))
    exists, active = np.array([1, 1, 1, 1, 0, 1], bool), np.array([1, 0, 1, 1, 1, 1], bool)
    vectors = rng.normal(size=(s2, n)) * 1e-3
    vectors[:, 0] = 3.0  # every spring on the nearly free mode (the pair's rigid rotation)
    contacts = Contacts(exists, vectors, rng.normal(size=s2) * 1e-6, *(np.ones(s2),) * 3, rng.random(s2))
    start = Motion(*(rng.normal(size=n) for _ in range(3)), active)
    for free_step, solve in ((_free_step, _solve_columns), (python_twin(_free_step), python_twin(_solve_columns))):
        work = _step_work(n, s2, s2 + 2)
        count = free_step(h, system, contacts, active, start, work)
        assert count == (exists & active).sum() + 2
        kappa, offsets = 10.0 ** rng.uniform(6, 9, count), rng.normal(size=count) * 1e-6
        kappa[1] = 0.0  # a column that carries nothing (a spring opened by the contact-loss iteration)
        _dense_columns(work, count, kappa, offsets, 0.0)
        dense = work.forces[:count].copy()
        tolerance = LAW_TOLERANCE * np.abs(dense).max()  # a step's
        errors = {}
        for name, tol in (("unrefined", np.inf), ("step", tolerance), ("refined", 0.0)):
            end = Motion(np.zeros(n), np.zeros(n), np.zeros(n), active.copy())
            _end_motion(h, work, count, solve(work, count, kappa, offsets, tol), dynamic, end)
            fast, slots = work.forces[:count], work.slot[: count - 2]
            assert fast[1] == 0.0
            assert name == "unrefined" or np.abs(fast - dense).max() < 1e-10 * np.abs(dense).max()
            springs = -kappa[: count - 2] * (offsets[: count - 2] + vectors[slots] @ end.u - work.const[: count - 2])
            errors[name] = np.abs(fast[: count - 2] - springs).max()  # each spring's force at the end state
        assert errors["unrefined"] > REFINE_FRACTION * tolerance  # the nearly free mode's round-off
        assert errors["step"] <= REFINE_FRACTION * tolerance and errors["refined"] <= 1e-4 * errors["unrefined"]
    small = rng.normal(size=(9, 9))
    small[0, 0] = 1e-14  # a zero pivot without row swaps
    b = rng.normal(size=9)
    for factor, lu_solve in ((_lu_factor, _lu_solve), (python_twin(_lu_factor), python_twin(_lu_solve))):
        lu, pivots = small.copy(), np.zeros(9, dtype=np.int64)
        factor(lu, pivots)
        assert np.allclose(lu_solve(lu, pivots, b), np.linalg.solve(small, b), rtol=1e-12, atol=0)


def test_the_velocity_transfer_block_gives_the_whole_transfer_on_the_dynamic_modes(demo):
    """The kernel's velocity transfers are the leading block of the dynamic modes (they lead:
    sorted eigenvalues): for any velocity on position z's dynamic modes the block's product,
    masked by z + 1's, is the whole transfer's; where the dynamic modes do not lead, the whole
    transfers are kept."""
    from nlrom.dynamics.stepper import KernelOperators, _velocity_block

    case, rom = demo
    ops = _operators(case, rom)
    block = KernelOperators.of(ops).transfer
    k = int(ops.dynamic_modes.sum(axis=1).max())
    assert block.shape == (ops.positions, k, k) and k < ops.eigenvalues.shape[1]
    rng = np.random.default_rng(3)
    for z in range(ops.positions):
        nxt = (z + 1) % ops.positions
        v = ops.dynamic_modes[z] * rng.normal(size=ops.eigenvalues.shape[1])
        whole = ops.dynamic_modes[nxt] * (ops.transfer[z] @ v)
        part = np.zeros_like(v)
        part[:k] = block[z] @ v[:k]
        assert np.allclose(ops.dynamic_modes[nxt] * part, whole, rtol=0, atol=1e-13 * np.abs(whole).max())
    shuffled = ops.dynamic_modes[:, ::-1].copy()
    assert _velocity_block(ops.transfer, shuffled) is ops.transfer


def test_the_kernel_compiles_once_whatever_arrays_the_caller_passes(demo):
    """A read-only step or brake array (e.g. a view from ``np.broadcast_to``) is another numba
    type than a writable one: without the copies in ``integrate`` each would
    compile ``run_steps`` again (about a minute on 2 cores)."""
    from nlrom.dynamics.stepper import run_steps

    case, rom = demo
    ops = _operators(case, rom)
    u, active = static_state(ops, 0)
    read_only = np.full(2, 1e-6)
    read_only.flags.writeable = False  # C-contiguous: np.ascontiguousarray would pass it on as it is
    integrate(ops, StepperState.at_rest(u, active), np.full(2, 1e-6))
    compiled = len(run_steps.signatures)
    integrate(ops, StepperState.at_rest(u, active), read_only, alpha=read_only, brake_torque=read_only)
    integrate(ops, StepperState.at_rest(u, active), [1e-6, 1e-6], brake_torque=20)
    assert len(run_steps.signatures) == compiled


@pytest.mark.parametrize("resolved", [None, RESOLVED_HZ])
def test_undamped_linear_fixed_position_conserves_energy(demo, resolved):
    """Every mode with inertia, or the modes above 20 kHz quasi-static (their strain energy
    follows the dynamic ones): total energy constant to 1e-10 over 1e5 steps. The drive
    contacts are their laws linearised at the static loads (unilateral=False), springs with an
    offset, and no brake: the pair swings about the springs' unloaded state."""
    case, rom = demo
    ops = stepper_operators(rom, 20.0, resolved_frequency=resolved, slot_gaps=slot_profile_gaps(case, rom))
    n = ops.eigenvalues.shape[1]
    u0 = np.zeros(n)
    u0[np.argsort(ops.eigenvalues[0])[1:4]] = 1e-6  # a few low modes displaced, no load
    active = ops.slot_exists[0].copy()
    active[ops.slots // 2 :] = False  # drive contacts as linear springs (coast ones stand open)
    springs = [
        law_linearisation(f, b, lam, e, 0.0)
        for f, b, lam, e in zip(
            ops.slot_linear_load[0], ops.slot_law_compliance[0], ops.slot_law_log[0], ops.slot_gap[0]
        )
    ]
    k, offset = np.array(springs).T * np.array([active, np.ones_like(active)])
    assert np.allclose(k[active], ops.slot_tangent_stiffness[0, active], rtol=1e-12)
    a0 = -(ops.eigenvalues[0] * u0 + ops.slot_vectors[0] @ (k * (ops.slot_vectors[0].T @ u0 + offset)))
    state = StepperState(u0, np.zeros(n), ops.dynamic_modes[0] * a0, active, active.copy())
    dt = np.full(100_001, 2 * math.pi / (20 * POSITIONS) / (1000 * math.pi / 30) / 20)
    energy = lambda: modal_energy(ops.eigenvalues[0], ops.slot_vectors[0], k, offset, state.u, state.v)
    integrate(ops, state, dt[:1], brake_torque=0.0, advance=False, unilateral=False)  # slaves the static modes
    start = energy()
    integrate(ops, state, dt[1:], brake_torque=0.0, advance=False, unilateral=False)
    assert abs(energy() / start - 1) < 1e-10


def _two_masses(m_p, m_g, gap):
    """One contact between two point masses (one DoF each), modal coordinates of diag(m_p, m_g);
    its spring law delta = B F (Lambda - ln(F) / 2) about 1e3 N/m at 1 N."""
    phi = np.diag([1 / math.sqrt(m_p), 1 / math.sqrt(m_g)])
    slot = (phi.T @ np.array([1.0, 1.0])).reshape(1, 2, 1)
    zeros = np.zeros((1, 2))
    ops = SimpleNamespace(
        eigenvalues=zeros,
        modal_damping=zeros,
        dynamic_modes=np.ones((1, 2)),
        slot_vectors=slot,
        slot_vectors_next=slot,
        slot_law_compliance=np.full((1, 1), 1e-4),
        slot_law_log=np.full((1, 1), 10.0),
        slot_law_log_next=np.full((1, 1), 10.0),
        slot_linear_load=np.ones((1, 1)),
        slot_linear_load_next=np.ones((1, 1)),
        slot_damping=np.zeros((1, 1)),
        slot_damping_next=np.zeros((1, 1)),
        slot_gap=np.full((1, 1), gap),
        slot_gap_next=np.full((1, 1), gap),
        slot_exists=np.ones((1, 1), dtype=bool),
        slot_next=np.zeros((1, 1), dtype=np.int64),
        slot_entering=np.zeros((1, 1), dtype=bool),
        slot_loaded=np.ones((1, 1), dtype=bool),
        brake=zeros,
        inertia_pinion=zeros,
        inertia_gear=zeros,
        transfer=np.eye(2)[None],
        transfer_displacement=np.eye(2)[None],
        dte_row=zeros,
        shaft_rows=np.zeros((1, 0, 2)),  # no drive-line
        shaft_damping=np.zeros(0),
        torque=0.0,
        gear_ratio=1.0,
        slots=1,
    )
    return ops, phi


@pytest.mark.parametrize("gap, steps", [(0.0, 1), (2.5e-7, 10)])
def test_two_mass_impact_follows_the_restitution_law(gap, steps):
    """Two point masses closing on one contact, at the start of a step or (gap 0.25 um at
    0.4 m/s, steps of 1 us) inside the third step, where the stepper has to locate it: after
    the impact the relative velocity is -e v, the momentum is kept and the energy lost is
    m_r (1 - e^2) v^2 / 2 (the spring starts unloaded, so it adds nothing)."""
    m_p, m_g, e, v0 = 2.0, 3.0, 0.56, 0.4
    ops, phi = _two_masses(m_p, m_g, gap)
    state = StepperState(
        np.zeros(2),
        np.linalg.solve(phi, np.array([-v0, 0.0])),
        np.zeros(2),
        np.zeros(1, dtype=bool),
        engaged=np.ones(1, dtype=bool),
    )  # the pair was in contact before: it closes again
    out, _ = integrate(ops, state, np.full(steps, 1e-6), restitution=e, brake_torque=0.0, advance=False)
    assert out["impacts"].sum() == 1
    before, after = np.array([-v0, 0.0]), phi @ state.v
    approach = lambda vel: -(vel[0] + vel[1])  # compression rate of the contact
    tolerance = 1e-12 if gap == 0 else 1e-6  # located to LOCATE_TOLERANCE of the gap
    assert approach(after) == pytest.approx(-e * approach(before), rel=tolerance)
    # slot coordinates point into each body: along the line from pinion to gear the pinion moves
    # by -q_p and the gear by +q_g, so the momentum is -m_p q_p' + m_g q_g'
    momentum = lambda vel: -m_p * vel[0] + m_g * vel[1]
    assert momentum(after) == pytest.approx(momentum(before), rel=1e-12)
    reduced = m_p * m_g / (m_p + m_g)
    lost = 0.5 * (m_p * before[0] ** 2 + m_g * before[1] ** 2) - 0.5 * (m_p * after[0] ** 2 + m_g * after[1] ** 2)
    assert lost == pytest.approx(0.5 * reduced * (1 - e**2) * v0**2, rel=tolerance)


def test_constant_low_speed_mean_dte_equals_the_ltca_ste(demo_rom_32):
    """At 500 rpm the mean DTE is the LTCA's mean STE (32 positions: the interpolation between
    positions of the tip-corner pairs' gaps, which grow as the square of the roll, is then
    below the tolerance; at 8 positions it is not)."""
    case, rom = demo_rom_32
    ops = _operators(case, rom)
    out, loss, _ = _constant_speed(ops, 500.0, 40, 40)
    settled = out["dte"][20 * 32 * 40 :]
    assert loss == 0 and out["impacts"].sum() == 0
    assert settled.mean() == pytest.approx(ops.ste.mean(), rel=0.01)


def _ramp(case, rom, torque, rpm_start, rpm_end, duration, path):
    manoeuvre = Manoeuvre(rpm_start * math.pi / 30, rpm_end * math.pi / 30, duration)
    return report(simulate(case, rom, torque, path, manoeuvre, progress=False))


@pytest.fixture(scope="module")
def relieved(demo, mesh_dir):
    """The demo pair with 20 um of linear tip relief on both gears (sized for about 60 N m)."""
    case = demo[0]
    case = dataclasses.replace(case, name="demo_relief", contact=dataclasses.replace(case.contact, tip_relief=20e-6))
    return case, build_rom(case, POSITIONS, mesh_dir)


@pytest.mark.parametrize("zeta", [0.03, 0.1])
def test_mesh_mode_free_vibration_has_the_tangent_frequency_and_the_mesh_damping_ratio(demo, zeta):
    """Released at a fixed position from its static equilibrium plus 1 % of the static DTE in
    the mesh mode (every mode with inertia, the contacts on their laws), the pair rings at the
    mesh mode of the laws' tangents at the static loads, damped (zeta_m 0.03: within 0.2 %; the
    laws' secants would give a mode 1.1 % lower), and decays with the case's mesh damping ratio (log
    decrement / 2 pi within 5 %)."""
    case, rom = demo
    ops = stepper_operators(rom, 20.0, (0.0, 0.0), zeta, None, slot_gaps=slot_profile_gaps(case, rom))
    static, active = static_state(ops, 0)
    stiffness = linearised_stiffness(ops, 0)
    values, vectors = np.linalg.eigh(stiffness)
    omega = 2 * math.pi * mesh_mode_frequencies(ops)[0]
    x = vectors[:, np.argmin(np.abs(np.sqrt(np.clip(values, 0, None)) - omega))]
    x *= 0.01 * (ops.dte_row[0] @ static) / abs(ops.dte_row[0] @ x)
    state = StepperState(static + x, np.zeros_like(x), -(stiffness @ x), active, active.copy())
    h = 2 * math.pi / omega / 80
    out, loss = integrate(ops, state, np.full(800, h), advance=False)
    assert loss == 0
    d = out["dte"] - ops.dte_row[0] @ static
    t = h * np.arange(1, len(d) + 1)
    i = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    crossings = t[i] - d[i] * h / (d[i + 1] - d[i])
    measured = (len(crossings) - 1) / (2 * (crossings[-1] - crossings[0]))
    if zeta < 0.05:  # at 0.1 a dashpot on the DTE rate alone is far from modal damping: it couples the modes
        assert measured == pytest.approx(omega / (2 * math.pi) * math.sqrt(1 - zeta**2), rel=2e-3)
        closed = np.flatnonzero(active)
        u_s = ops.slot_vectors[0][:, closed]
        secant = np.linalg.eigvalsh(np.diag(ops.eigenvalues[0]) + (u_s * ops.slot_stiffness[0, closed]) @ u_s.T)
        secant_mode = np.sqrt(secant[np.argmin(np.abs(np.sqrt(np.clip(secant, 0, None)) - omega))]) / (2 * math.pi)
        assert measured > 1.008 * secant_mode
    peaks = np.abs(d)[1:-1][(np.abs(d)[1:-1] >= np.abs(d)[:-2]) & (np.abs(d)[1:-1] >= np.abs(d)[2:])]
    decrement = -math.log(peaks[-1] / peaks[0]) / (2 * math.pi * (len(peaks) - 1) / 2)
    assert decrement == pytest.approx(zeta, rel=0.05)


def _mesh_mode_decay(ops, x, periods=10):
    """(frequency Hz, damping ratio) of the pair released at position 0 from its static state
    plus ``x``: the DTE's zero crossings and the log decrement of its peaks (from the second)."""
    static, active = static_state(ops, 0)
    stiffness = linearised_stiffness(ops, 0)
    state = StepperState(static + x, np.zeros_like(x), -(stiffness @ x) * ops.dynamic_modes[0], active, active.copy())
    omega = 2 * math.pi * mesh_mode_frequencies(ops)[0]
    h = 2 * math.pi / omega / 80
    out, loss = integrate(ops, state, np.full(80 * periods, h), advance=False)
    assert loss == 0
    d = out["dte"] - ops.dte_row[0] @ static
    t = h * np.arange(1, len(d) + 1)
    i = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))[1:]
    crossings = t[i] - d[i] * h / (d[i + 1] - d[i])
    a = np.abs(d)
    peaks = a[1:-1][(a[1:-1] >= a[:-2]) & (a[1:-1] >= a[2:])][1:]
    decrement = -math.log(peaks[-1] / peaks[0]) / (2 * math.pi * (len(peaks) - 1) / 2)
    return (len(crossings) - 1) / (2 * (crossings[-1] - crossings[0])), decrement


def test_quasi_static_damping_keeps_the_mesh_mode_damping_at_any_band(demo):
    """The demo pair's mesh mode (7.5 kHz under the torque drive) with the case's body damping
    (stiffness-proportional, 1 % at 5 kHz: 6 % on the 31 kHz tooth modes) and a 3 % mesh
    dashpot, released at a fixed position. With ``quasi_static_damping`` (the modes above the
    band keep the body damping of their deformation, Kelvin-Voigt) and the modes above 20 kHz
    quasi-static it decays as with every mode dynamic (damping ratio within 5 %, frequency
    within 1.5 %), and that damping ratio is the complex eigenvalue's of the damped linear pair
    (within 5 %). Without it (the default) the mesh mode loses more than a fifth of its damping
    at a 20 kHz band (0.032 against 0.043; docs/dynamics.md, resolved band)."""
    case, rom = demo
    damping = (0.0, case.dynamics.rayleigh_stiffness)
    gaps = slot_profile_gaps(case, rom)
    every = stepper_operators(rom, 20.0, damping, 0.03, None, slot_gaps=gaps)
    kelvin_voigt = stepper_operators(rom, 20.0, damping, 0.03, 20000.0, slot_gaps=gaps, quasi_static_damping=True)
    undamped = stepper_operators(rom, 20.0, damping, 0.03, 20000.0, slot_gaps=gaps)
    stiffness = linearised_stiffness(every, 0)
    values, vectors = np.linalg.eigh(stiffness)
    omega = 2 * math.pi * mesh_mode_frequencies(every)[0]
    x = vectors[:, np.argmin(np.abs(np.sqrt(np.clip(values, 0, None)) - omega))]
    x *= 0.01 * (every.dte_row[0] @ static_state(every, 0)[0]) / abs(every.dte_row[0] @ x)
    f_every, zeta_every = _mesh_mode_decay(every, x)
    f_banded, zeta_banded = _mesh_mode_decay(kelvin_voigt, x)
    _, zeta_undamped = _mesh_mode_decay(undamped, x)
    # the damped linear pair: M = I, C = diag(c) + c_m r r^T (r the DTE row), its eigenvalue nearest omega
    _, active = static_state(every, 0)
    dashpot = every.slot_damping[0, np.flatnonzero(active & every.slot_exists[0])].sum()
    c = np.diag(every.modal_damping[0]) + dashpot * np.outer(every.dte_row[0], every.dte_row[0])
    n = len(values)
    s = np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-stiffness, -c]]))
    s = s[np.argmin(np.abs(s - 1j * omega))]
    assert zeta_every == pytest.approx(-s.real / abs(s), rel=0.05)
    assert zeta_banded == pytest.approx(zeta_every, rel=0.05)
    assert f_banded == pytest.approx(f_every, rel=0.015)
    assert zeta_undamped < 0.8 * zeta_every


def test_the_case_key_sets_the_quasi_static_damping_and_refuses_other_values(demo):
    """``[dynamics] quasi_static_damping``: "body" gives the modes above the band their Rayleigh
    damping a + b lambda, "none" (the default) none, the dynamic modes theirs either way; any
    other value is refused naming the key and the allowed values."""
    case, rom = demo
    default = run_operators(case, rom, 20.0)
    body = run_operators(case.with_values({"dynamics.quasi_static_damping": "body"}), rom, 20.0)
    quasi = default.dynamic_modes == 0
    rayleigh = case.dynamics.rayleigh_mass + case.dynamics.rayleigh_stiffness * default.eigenvalues
    assert quasi.any() and np.all(default.modal_damping[quasi] == 0.0)
    assert np.allclose(body.modal_damping, rayleigh, rtol=1e-12, atol=0.0)
    assert np.array_equal(default.modal_damping[~quasi], body.modal_damping[~quasi])
    with pytest.raises(NlromInputError, match="quasi_static_damping"):
        case.with_values({"dynamics.quasi_static_damping": "kelvin"})


def _at_position(ops, z):
    """The operators with position z first (for fixed-position runs, ``advance=False``)."""
    rolled = {
        f.name: np.roll(getattr(ops, f.name), -z, axis=0)
        for f in dataclasses.fields(ops)
        if isinstance(getattr(ops, f.name), np.ndarray) and getattr(ops, f.name).shape[:1] == (ops.positions,)
    }
    return dataclasses.replace(ops, **rolled)


def test_springs_follow_their_laws_at_a_torque_other_than_the_linearisation_torque(demo):
    """The operators linearised at 20 N m, the pair loaded by 60 N m at a fixed position (5: the
    ROM's static solution and the LTCA agree there to 2e-6; at positions 0-4, where a strip is
    clipped at a flank end, to 0.1-0.9 %), heavily damped (the pair's relative rotation has
    inertia and no body stiffness) and the body modes quasi-static: the DTE settles on the ROM's
    static solution at 60 N m on the spring laws (:func:`static_solution`, linearised there) to
    1e-7 and on the LTCA's STE at 60 N m within 1e-3; springs fixed at their 20 N m secants
    would be off by more than 1 %."""
    case, rom = demo
    gaps = slot_profile_gaps(case, rom)
    z = 5
    ops = _at_position(stepper_operators(rom, 20.0, (1e5, 0.0), resolved_frequency=1e-3, slot_gaps=gaps), z)
    high = _at_position(stepper_operators(rom, 60.0, resolved_frequency=1e-3, slot_gaps=gaps), z)
    static, active = static_state(ops, 0)
    state = StepperState(static, np.zeros_like(static), np.zeros_like(static), active, active.copy())
    out, loss = integrate(ops, state, np.full(400, 1e-5), brake_torque=60.0 * ops.gear_ratio, advance=False)
    want = high.dte_row[0] @ static_state(high, 0)[0]
    assert loss == 0 and out["dte"][-1] == pytest.approx(want, rel=1e-7)
    assert out["dte"][-1] == pytest.approx(rom.ste[list(rom.torques).index(60.0), z, 0], rel=1e-3)
    closed = np.flatnonzero(active)
    u_s, k, e = ops.slot_vectors[0][:, closed], ops.slot_stiffness[0, closed], ops.slot_gap[0, closed]
    secant = np.linalg.solve(
        np.diag(ops.eigenvalues[0]) + (u_s * k) @ u_s.T, 60.0 * ops.gear_ratio * ops.brake[0] - u_s @ (k * e)
    )
    assert abs(ops.dte_row[0] @ secant / want - 1) > 0.01


def test_speed_up_through_the_mesh_mode_peaks_where_the_mesh_frequency_meets_it(demo):
    """A ramp across the primary resonance with the contacts as linear springs (zeta_m 0.05),
    speed-driven pinion: the largest first mesh harmonic per gear revolution sits where
    z_p n / 60 = f_mode, f_mode the mean over positions of the mesh mode computed with every
    mode's inertia (the stepper keeps only those below 20 kHz), within the speed step of one
    gear revolution. (The torque drive's eigenvalues are checked by free vibration in
    tests/test_dynamics_drive.py.)"""
    case, rom = demo
    ops = _operators(case, rom, mesh_damping=0.05, drive="speed")
    predicted = mesh_mode_frequencies(ops).mean() * 60 / case.pinion.teeth
    manoeuvre = Manoeuvre(0.8 * predicted * math.pi / 30, 1.2 * predicted * math.pi / 30, 0.4)
    substeps, per_revolution = 8, case.gear.teeth * POSITIONS * 8
    angle_step = 2 * math.pi / (case.pinion.teeth * POSITIONS * substeps)
    total = int(manoeuvre.total_angle() / angle_step) // per_revolution * per_revolution
    times = manoeuvre.time_at_angle(np.arange(total + 1) * angle_step)
    u, active = static_state(ops, 0)
    state = StepperState.at_rest(u, active)
    out, _ = integrate(
        ops, state, np.diff(times), np.full(total, manoeuvre.acceleration), substeps=substeps, unilateral=False
    )
    dte = out["dte"].reshape(-1, per_revolution)
    first_harmonic = np.abs(np.fft.rfft(dte - dte.mean(axis=1, keepdims=True), axis=1)[:, case.gear.teeth])
    speed = (manoeuvre.speed_start + manoeuvre.acceleration * times[1:]).reshape(dte.shape).mean(axis=1) * 30 / math.pi
    peak = speed[np.argmax(first_harmonic)]
    assert abs(peak - predicted) <= np.diff(speed).max(), (peak, predicted)
    assert first_harmonic.max() > 3 * first_harmonic[[0, -1]].max()  # a resonance, not a trend


def test_contact_loss_and_impacts_near_resonance_at_small_torque_none_far_from_it(relieved, tmp_path):
    """Tip relief sized for about 60 N m: at 60 N m and 500-600 rpm every loaded pair stays in
    contact; at 5 N m across the primary resonance loaded pairs open and close again (impacts)."""
    case, rom = relieved
    far = _ramp(case, rom, 60.0, 500.0, 600.0, 0.2, tmp_path / "far.h5")
    assert far.contact_loss_steps == 0 and far.impacts == 0
    f_mode = mesh_mode_frequencies(_operators(case, rom, torque=5.0)).mean()
    near_file = tmp_path / "near.h5"
    near = _ramp(case, rom, 5.0, 2.8 * f_mode, 3.2 * f_mode, 0.1, near_file)
    assert near.contact_loss_steps > 0 and near.impacts > 0
    with h5py.File(near_file) as f:  # every counted impact is logged with its time, pair and speeds
        assert len(f["impact_time_s"]) == near.impacts
        assert np.all(f["impact_approach_m_s"][()] > 0)
        assert np.allclose(
            f["impact_rebound_m_s"][()], -case.contact.restitution_coefficient * f["impact_approach_m_s"][()]
        )


def test_step_plan_resolves_every_revolution_with_the_steps_of_a_constant_time_step():
    """The seed's speed-up (1000 to 5000 rpm in 20 s, hcr_spur, 32 positions, 60 kHz resolved
    with 10 steps per period): every pinion revolution's largest step dt = dtheta / Omega_min
    resolves 60 kHz with at least 10 steps, one substep multiple fewer would not, and the run
    takes about 10 x 60 kHz x 20 s steps (a constant time step) instead of the 54 substeps
    of 1000 rpm all the way (36.3 million)."""
    case = load_case(CASES / "hcr_spur.toml")
    manoeuvre = Manoeuvre(1000 * math.pi / 30, 5000 * math.pi / 30, 20.0)
    plan = step_plan(case, 32, manoeuvre, 60000.0)
    multiple = plan.samples // math.gcd(plan.samples, 32)
    for r in range(len(plan.steps)):
        angles = np.linspace(2 * math.pi * r, min(2 * math.pi * (r + 1), manoeuvre.total_angle()), 5)
        slowest = manoeuvre.speed_at(manoeuvre.time_at_angle(angles)).min()
        assert plan.angle_step(r) / slowest * 60000.0 <= 1 / 10 + 1e-12
        coarser = 2 * math.pi / (21 * 32 * (plan.substeps[r] - multiple))
        assert plan.substeps[r] - multiple < plan.samples / 32 or coarser / slowest * 60000.0 > 1 / 10
    assert plan.substeps[0] == 54 and plan.substeps[-1] == 12
    assert 12.0e6 <= plan.total <= 1.07 * 12.0e6  # the ceilings per revolution (5000 rpm: 12 for 11.2)
    assert plan.records == (len(plan.steps) - 1) * 21 * 64 + plan.steps[-1] // plan.stride(len(plan.steps) - 1)


def test_speed_following_steps_give_the_fixed_steps_dte(demo_rom_32, tmp_path):
    """A speed-up from 1500 to 6000 rpm (demo, 32 positions, 20 N m): the plan that follows
    the speed (38 substeps per position down to 10) against every revolution at the first one's 38
    substeps (twice the steps): no contact loss in either, mean and peak-to-peak DTE per gear
    revolution within 0.3 % and 0.5 %, its first mesh harmonic within 0.05 % (measured 0.09 /
    0.1 / 0.006 %; the Newmark period error of the 7.2 kHz mesh mode at the coarsest step,
    (omega h)^2 / 12, is 0.05 %)."""
    case, rom = demo_rom_32
    manoeuvre = Manoeuvre(1500 * math.pi / 30, 6000 * math.pi / 30, 0.1)
    following = simulate(case, rom, 20.0, tmp_path / "following.h5", manoeuvre, progress=False)
    with h5py.File(following) as f:
        substeps = f["revolution_substeps"][()]
        steps = int(f.attrs["total_steps"])
    fixed_case = dataclasses.replace(
        case, dynamics=dataclasses.replace(case.dynamics, steps_per_position=int(substeps[0]))
    )
    fixed = simulate(fixed_case, rom, 20.0, tmp_path / "fixed.h5", manoeuvre, progress=False)
    with h5py.File(fixed) as f:
        assert substeps[-1] < substeps[0] / 3 and steps < 0.6 * int(f.attrs["total_steps"])
    a, b = report(following), report(fixed)
    assert a.contact_loss_steps == b.contact_loss_steps == 0 and len(a.mean_dte_um) == len(b.mean_dte_um) >= 3
    assert np.abs(a.mean_dte_um / b.mean_dte_um - 1).max() < 3e-3
    assert np.abs(a.p2p_dte_um / b.p2p_dte_um - 1).max() < 5e-3
    assert np.abs(a.harmonics_um[:, 0] / b.harmonics_um[:, 0] - 1).max() < 5e-4


def test_run_file_checkpoint_resume_and_report(demo, tmp_path, monkeypatch):
    case, rom = demo
    manoeuvre = Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15)  # three pinion revolutions
    whole = simulate(case, rom, 20.0, tmp_path / "whole.h5", manoeuvre, progress=False)
    with pytest.raises(NlromInputError, match="--force"):
        simulate(case, rom, 20.0, whole, manoeuvre, progress=False)
    import nlrom.dynamics.run as run_module

    calls = {"n": 0}
    real_append = run_module.append_rows

    def dying_append(f, data):
        real_append(f, data)
        calls["n"] += 1
        if calls["n"] == 3:  # two appends per chunk (records, impact log): the second chunk's records,
            raise KeyboardInterrupt  # then the run dies before its checkpoint

    monkeypatch.setattr(run_module, "append_rows", dying_append)
    target = tmp_path / "resumed.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate(case, rom, 20.0, target, manoeuvre, progress=False)
    partial = target.with_name(target.name + ".partial")
    assert partial.exists() and not target.exists()
    monkeypatch.setattr(run_module, "append_rows", real_append)
    simulate(case, rom, 20.0, target, manoeuvre, resume=True, progress=False)
    with h5py.File(whole) as a, h5py.File(target) as b:
        assert a.attrs["status"] == b.attrs["status"] == "complete"
        assert np.array_equal(a["dte_m"][()], b["dte_m"][()])
        samples = int(b.attrs["samples_per_mesh_cycle"])
        assert samples >= case.dynamics.samples_per_mesh_cycle
        # one chunk per pinion revolution, each with the same records per mesh cycle however many steps it takes
        rows = np.diff(b["chunk_end_record"][()], prepend=0)
        assert len(b["dte_m"]) == rows.sum() and b["chunk_end_step"][-1] == b.attrs["total_steps"]
        assert np.all(rows[:-1] == case.pinion.teeth * samples) and 0 < rows[-1] <= case.pinion.teeth * samples
        assert np.all(np.diff(b["revolution_substeps"][()]) <= 0)  # a speed-up: fewer steps as it speeds up
    rep = report(target).summary()
    assert rep["torque_Nm"] == 20.0 and rep["speed_range_rpm"][0] >= 900
    assert rep["mesh_cycles"] == len(h5py.File(target)["dte_m"]) // samples


def test_a_diverging_run_stops_with_a_message_and_keeps_its_file(demo, tmp_path, monkeypatch):
    """Negative modal damping (an unstable system) makes the state blow up: the run stops with
    RunDiverged naming the time and speed, and the partial file is kept, marked diverged."""
    case, rom = demo
    import nlrom.dynamics.run as run_module

    make_unstable(monkeypatch, run_module)
    target = tmp_path / "bad.h5"
    with pytest.raises(run_module.RunDiverged, match="diverged at t ="):
        simulate(case, rom, 20.0, target, Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.3), progress=False)
    partial = target.with_name(target.name + ".partial")
    assert partial.exists() and not target.exists()
    with h5py.File(partial) as f:
        assert f.attrs["status"] == "diverged" and 0 < f.attrs["steps_done"] < f.attrs["total_steps"]


def test_speed_table_time_of_angle_is_exact():
    """A speed table (up, hold, down): t(theta) inverts the piecewise-quadratic angle exactly,
    against a fine trapezoidal integral of Omega(t)."""
    times, rpm = (0.0, 0.2, 0.5, 0.6), (600.0, 1800.0, 1800.0, 900.0)
    manoeuvre = Manoeuvre.from_table(times, tuple(np.array(rpm) * math.pi / 30))
    t = np.linspace(0.0, 0.6, 600_001)
    angle = np.concatenate(
        [[0.0], np.cumsum(0.5 * (manoeuvre.speed_at(t[1:]) + manoeuvre.speed_at(t[:-1])) * np.diff(t))]
    )
    assert manoeuvre.total_angle() == pytest.approx(angle[-1], rel=1e-10)  # round-off of 6e5 sums
    probe = np.linspace(0.0, angle[-1], 97)
    assert np.abs(manoeuvre.time_at_angle(probe) - np.interp(probe, angle, t)).max() < 1e-9
    rpm_per_s = np.array([1200 / 0.2, 0.0, -900 / 0.1])
    assert manoeuvre.acceleration_at(np.array([0.1, 0.3, 0.55])) == pytest.approx(rpm_per_s * math.pi / 30, rel=1e-12)


def test_torque_table_quasi_static_dte_follows_the_ste_at_the_current_torque(demo_rom_32, tmp_path):
    """500 rpm, pinion torque 20 -> 60 N m over 0.6 s: per gear revolution the mean DTE equals
    the LTCA STE at that revolution's mean torque within 1 % (brake and springs follow T(t))."""
    case, rom = demo_rom_32
    speed = 500 * math.pi / 30
    manoeuvre = Manoeuvre.from_table((0.0, 0.6), (speed, speed), (20.0, 60.0))
    path = simulate(case, rom, None, tmp_path / "table.h5", manoeuvre, progress=False)
    with h5py.File(path) as f:
        per_revolution = case.gear.teeth * int(f.attrs["samples_per_mesh_cycle"])
        rows = len(f["dte_m"]) // per_revolution * per_revolution
        dte = f["dte_m"][:rows].reshape(-1, per_revolution).mean(axis=1)
        time = f["time_s"][:rows].reshape(-1, per_revolution).mean(axis=1)
        assert f.attrs["contact_loss_steps"] == 0
    ops = _operators(case, rom)
    for d, t in list(zip(dte, time))[1:]:
        assert d == pytest.approx(at_torque(ops, rom, 20.0 + 40.0 * t / 0.6).ste.mean(), rel=0.01)


@pytest.mark.slow  # a bearing ROM of its own: 30 s; tests/test_reduction.py keeps the bearing ROM against the full FE
def test_bearing_hubs_add_the_bearings_deflection_to_the_quasi_static_dte(demo, mesh_dir, tmp_path):
    """[rom] hub = "bearing": at 500 rpm the mean DTE exceeds the LTCA's STE (bores held) by the
    two bearings' deflection along the line of action, (T / r_bp)(1 / k_p + 1 / k_g), within 1 %,
    and the run's STE (the ROM's own static DTE) equals the mean DTE within 1 %. (Nominal path
    alone: at 8 positions the interpolated tip-corner gaps move the mean DTE by 3 %, see
    test_constant_low_speed_mean_dte_equals_the_ltca_ste.)"""
    case = dataclasses.replace(demo[0], rom=dataclasses.replace(demo[0].rom, hub="bearing"))
    rom = build_rom(case, POSITIONS, mesh_dir)
    path = simulate(
        case, rom, 20.0, tmp_path / "bearing.h5", Manoeuvre(500 * math.pi / 30, 500 * math.pi / 30, 0.1), progress=False
    )
    with h5py.File(path) as f:
        half = len(f["dte_m"]) // 2
        dte, model_ste = f["dte_m"][half:].mean(), f["ste_m"][half:].mean()
    ltca_ste = _operators(case, rom).ste.mean()  # the LTCA's (bores held), stored in the ROM
    bearings = (
        20.0
        / rom.base_radius_pinion
        * (1 / case.lumped.pinion_radial_bearing_stiffness + 1 / case.lumped.gear_radial_bearing_stiffness)
    )
    assert dte - ltca_ste == pytest.approx(bearings, rel=0.01)
    assert dte == pytest.approx(model_ste, rel=0.01)
