"""Drive-line, dynamic tooth loads and settling at constant speed on the NASA gear-noise rig's
pair (cases/nasa_rig_28.toml, its ROM built here once: about 45 s).

Physics asserted: the free pair's drive-line modes against the closed-form torsional chain; the
tooth load of a quasi-static run against the LTCA's static pair load; the pair loads summing
to the mesh force and the dynamic factor tending to 1; a settled run repeating itself from one
gear revolution to the next."""

import dataclasses
import math

import h5py
import numpy as np
import pytest
import scipy.linalg

from conftest import CASES

TORQUE = 33.73


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    from nlrom.case import load_case
    from nlrom.reduction.rom import reduced_model

    case = load_case(CASES / "nasa_rig_28.toml")
    rom, _ = reduced_model(case, mesh_dir=tmp_path_factory.mktemp("meshes"))
    return case, rom


def _run(case, rom, rpm, path, revolutions=1):
    from nlrom.dynamics.run import Manoeuvre, simulate
    from nlrom.post.dte import report
    from nlrom.post.tooth_load import tooth_load_keys

    speed = rpm * math.pi / 30
    duration = revolutions * 2 * math.pi / speed * (1 + 1e-9)  # 28/28: a gear revolution is a pinion revolution
    simulate(case, rom, TORQUE, path, Manoeuvre(speed, speed, duration), force=True, progress=False, settled=True)
    return tooth_load_keys(path, report(path).speed_rpm)


def _chain_modes(inertias, shafts):
    """Natural frequencies (Hz) of a free torsional chain: inertias J_i, springs k_i between i and i + 1."""
    n = len(inertias)
    k = np.zeros((n, n))
    for i, s in enumerate(shafts):
        k[np.ix_([i, i + 1], [i, i + 1])] += s * np.array([[1, -1], [-1, 1]])
    values = scipy.linalg.eigh(k, np.diag(inertias), eigvals_only=True)
    return np.sqrt(np.clip(values, 0, None))[1:] / (2 * math.pi)


def _rig_chain_modes(case, rom, motor_inertia):
    """The closed-form chain motor - k_in - pinion - mesh - gear - k_out - load of the rig (1:1),
    the bodies' rigid inertias and the ROM's mean torsional mesh stiffness T r_bp / STE."""
    d = case.driveline
    mesh = TORQUE * rom.base_radius_pinion / rom.ste[rom.torques.tolist().index(TORQUE), :, 0].mean()
    inertias = [motor_inertia, rom.pinion.polar_inertia(), rom.gear.polar_inertia(), d.load_inertia]
    return _chain_modes(inertias, [d.input_shaft_stiffness, mesh, d.output_shaft_stiffness])


def test_free_pair_drive_line_modes_equal_the_closed_form_chain(rig):
    """motor - input shaft - pinion - mesh - gear - output shaft - load (1:1, the gear's rotation
    taken in the pinion's sense), the mesh spring the ROM's mean torsional mesh stiffness
    T r_bp / STE: the two drive-line modes within 0.5 % (the mesh mode is the bodies' own, not
    a lumped spring's); the stepper's operators (the Campbell diagram's linearised pair) give
    the same two."""
    from nlrom.dynamics.campbell import linearised_modes
    from nlrom.dynamics.run import run_operators
    from nlrom.reduction.rom import coupled_modes

    case, rom = rig
    expected = _rig_chain_modes(case, rom, case.driveline.motor_inertia)
    free = coupled_modes(rom, 0, rom.torques.tolist().index(TORQUE), driveline=case.driveline)
    assert free[:2] == pytest.approx(expected[:2], rel=5e-3)
    assert 6.0 < free[0] < 7.5 and 500 < free[1] < 800  # TM-103232 Table II: 6.56 Hz, and 525 Hz (printed 52.5)
    values, _ = linearised_modes(run_operators(case, rom, TORQUE), 0)
    stepper = np.sqrt(np.sort(values)[:2]) / (2 * math.pi)
    assert stepper == pytest.approx(expected[:2], rel=5e-3)
    assert coupled_modes(rom, 0, 0).tolist() == rom.coupled_modes_Hz.tolist()  # without it: the ROM's own


def test_quasi_static_tooth_load_is_the_ltca_pair_load(rig, tmp_path):
    """At 200 rpm (mesh frequency 93 Hz, the mesh mode 5 kHz) the tooth load over roll equals
    the LTCA's static pair load within 1 % of T / r_b at the ROM's positions (between them the
    static curve is linear, the run's geometry too, but not the load), the pair loads of every
    record sum to T / r_b within 1 % and the dynamic factor is within 2 % of 1."""
    case, rom = rig
    keys = _run(case, rom, 200.0, tmp_path / "run.h5")
    load = keys["tooth_load"]
    static = load["static_N"]
    with h5py.File(tmp_path / "run.h5") as f:
        rolls = f["slot_roll_m"][()]
        length, r_bg = f.attrs["line_of_action_length_m"], f.attrs["base_radius_gear_m"]
        mesh = f["contact_force_N"][:, : rolls.shape[1] // 2].astype(float).sum(axis=1)
    table = np.degrees((length - rolls[:, : rolls.shape[1] // 2]) / r_bg)
    table = table[np.isfinite(table)]
    roll = np.asarray(load["roll_deg"])
    at_positions = np.array([np.min(np.abs(table - r)) < 1e-6 for r in roll])
    assert at_positions.sum() >= 60  # every ROM position along the path, corner windows included
    error = np.abs(np.asarray(load["force_N"]["mean"]) - np.asarray(load["static_pair_N"])) / static
    assert error[at_positions].max() < 0.01
    assert np.abs(mesh / static - 1).max() < 0.01
    assert abs(keys["dynamic_factor"]["peak_K_v"] - 1) < 0.02
    assert load["static_N"] == pytest.approx(TORQUE / rom.base_radius_pinion)
    loaded = np.asarray(load["static_pair_N"]) > 0.02 * static
    assert load["zero_force_roll_deg"][0][1] < roll[loaded].min()  # unloaded only outside the loaded path


def test_settled_run_repeats_from_one_gear_revolution_to_the_next(rig, tmp_path):
    """6000 rpm (TM-103232 Fig. 7(c)): settled by the criterion (tooth loads repeat within 0.03 %
    of T / r_b), then the two recorded gear revolutions agree within 0.1 % in tooth load."""
    case, rom = rig
    keys = _run(case, rom, 6000.0, tmp_path / "run.h5", revolutions=2)
    settle = keys["settle"]
    assert settle["settled"] and settle["settle_change"] <= settle["settle_tolerance"] == 3e-4
    static = keys["tooth_load"]["static_N"]
    with h5py.File(tmp_path / "run.h5") as f:
        per_revolution = int(f.attrs["gear_teeth"] * f.attrs["samples_per_mesh_cycle"])
        forces = f["contact_force_N"][: 2 * per_revolution].astype(float)
    first, second = forces[:per_revolution], forces[per_revolution:]
    assert np.abs(second - first).max() / static < 1e-3


def test_drive_line_side_without_its_shaft_is_refused():
    from nlrom.case import parse_case
    from nlrom.errors import CaseError

    text = (CASES / "demo.toml").read_text() + "\n[driveline]\nmotor_inertia_kg_m2 = 0.2\n"
    with pytest.raises(CaseError, match="input_shaft_stiffness_Nm_per_rad"):
        parse_case(text)


def test_per_body_tip_relief_is_each_body_s_own_depth():
    """The pinion's depth at the pinion's tip (the end of the path), the gear's at the gear's."""
    from nlrom.case import load_case
    from nlrom.contact.ltca import profile_separation
    from nlrom.geometry import pair_geometry

    case = load_case(CASES / "nasa_rig_28.toml")
    pair = pair_geometry(case)
    spec = case.contact
    assert spec.tip_relief == pytest.approx((23e-6, 25e-6))
    ends = np.array([pair.active_start, pair.active_end])
    gap = profile_separation(pair, spec.tip_relief, spec.tip_relief_length, ("drive",), 0.0, "drive", ends, 0.0)
    assert gap == pytest.approx([25e-6, 23e-6], rel=1e-9)
    middle = dataclasses.replace(spec, tip_relief=24e-6)
    one = profile_separation(pair, middle.tip_relief, spec.tip_relief_length, ("drive",), 0.0, "drive", ends, 0.0)
    assert one == pytest.approx([24e-6, 24e-6], rel=1e-9)


def test_reduce_campbell_and_coupled_modes_include_the_drive_line(rig, tmp_path):
    """``reduce --json``'s coupled modes start with the drive-line's (6.7 Hz), its mesh mode stays
    the mesh's (kHz, chosen under the mesh's own load), and the Campbell diagram holds both."""
    from nlrom.cli.rom import rom_summary
    from nlrom.dynamics.run import run_campbell
    from nlrom.reduction.views import coupled_mode_vectors

    case, rom = rig
    summary = rom_summary(case, rom)
    assert 6.0 < summary["coupled_modes_Hz"][0] < 7.5
    assert summary["mesh_mode_Hz"]["mean"] > 4000
    assert summary["driveline"]["input_shaft_stiffness"] == 341.0
    modes = coupled_mode_vectors(rom, 0, 0, 4, case.driveline)
    assert modes.frequencies_Hz[:2] == pytest.approx(summary["coupled_modes_Hz"][:2], rel=1e-6)  # two LAPACK paths
    assert modes.vectors.shape[1] == rom.pinion.dofs[0] + rom.gear.dofs[0] and modes.driveline_vectors.shape == (4, 2)
    diagram = run_campbell(case, rom, TORQUE)
    means = diagram.frequencies_Hz.mean(axis=0)
    assert 6.0 < means[0] < 7.5 and np.any(np.abs(means - summary["mesh_mode_Hz"]["mean"]) < 500)


def test_the_drive_line_windup_strains_no_contact(rig):
    """The shafts' static windup turns the pair as a whole by 0.019 rad from the manoeuvre's angle
    (the motor and load are far heavier); the contacts must not feel it: the static pair loads
    with the drive-line equal those of the pair alone within 0.5 % of T / r_b at every position
    (they were 8 % off before the slot vectors were made free of the pair's rigid turn)."""
    from nlrom.dynamics.operators import static_solution
    from nlrom.dynamics.run import run_operators

    case, rom = rig
    with_line = run_operators(case, rom, TORQUE)
    alone = run_operators(dataclasses.replace(case, driveline=None), rom, TORQUE)
    turn = [(with_line.mode_shapes[z] @ static_solution(with_line, z)[0])[0] for z in (0, 9)]
    assert min(abs(t) for t in turn) > 0.01  # the pinion's central rotation: the pair really turns
    static = TORQUE / rom.base_radius_pinion
    worst = max(
        np.abs(static_solution(with_line, z)[2] - static_solution(alone, z)[2]).max()
        for z in range(with_line.positions)
    )
    assert worst / static < 5e-3


def test_speed_drive_holds_the_input_shaft_at_the_motor(rig):
    """Under the speed drive the motor follows the manoeuvre: the input shaft is grounded at it
    and the motor's inertia takes no part. The stepper's two lowest modes equal the chain
    ground - k_in - pinion - mesh - gear - k_out - load (a motor of 1e9 kg m^2 in the free
    chain's closed form) within 0.5 %."""
    from nlrom.dynamics.campbell import linearised_modes
    from nlrom.dynamics.run import run_operators

    case, rom = rig
    speed = dataclasses.replace(case, dynamics=dataclasses.replace(case.dynamics, pinion_drive="speed"))
    expected = _rig_chain_modes(case, rom, 1e9)
    values, _ = linearised_modes(run_operators(speed, rom, TORQUE), 0)
    stepper = np.sqrt(np.sort(values)[:2]) / (2 * math.pi)
    assert stepper == pytest.approx(expected[:2], rel=5e-3)
