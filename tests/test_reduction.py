"""Craig-Bampton NL-ROM: static exactness, modal accuracy, state transfer, LTCA check, file."""

import json

import numpy as np
import pytest

from nlrom.case import load_case
from nlrom.cli import main
from nlrom.contact.compliance import contact_weight_vectors
from nlrom.fe.body_model import body_model
from nlrom.mesh import body_meshes
from nlrom.reduction.basis import position_basis
from nlrom.dynamics.operators import slot_profile_gaps
from nlrom.reduction.rom import (
    _shift_basis,
    contact_slots,
    build_rom,
    load_rom,
    prepare_body,
    rom_inputs_hash,
    rom_pair,
    rom_static_ste,
    save_rom,
)

from conftest import CASES

POSITIONS = 8


@pytest.fixture(scope="module")
def demo_case():
    return load_case(CASES / "demo.toml")


@pytest.fixture(scope="module")
def demo_rom(demo_case, tmp_path_factory):
    return build_rom(demo_case, POSITIONS, tmp_path_factory.mktemp("meshes"))


@pytest.fixture(scope="module")
def pinion_parts(demo_case, tmp_path_factory):
    pair = rom_pair(demo_case, POSITIONS)
    mesh = body_meshes(demo_case, 2, tmp_path_factory.mktemp("m2"))["pinion"].body
    slots, _ = contact_slots(pair, np.arange(POSITIONS) / POSITIONS)
    ops, full, interfaces, aux, _ = prepare_body(demo_case, pair, mesh, slots, 0.3 * pair.pinion.normal_module)
    return pair, mesh, slots, ops, interfaces, aux


def test_unit_loads_at_masters_give_the_full_fe_displacements(demo_case, demo_rom, pinion_parts):
    """Hub held: ROM interface flexibility == full FE flexibility at the contact masters."""
    pair, mesh, slots, ops, interfaces, aux = pinion_parts
    fixed = body_model(demo_case, "pinion", "fixed", mesh=mesh)
    from scipy.sparse.linalg import splu

    factor = splu(fixed.central.stiffness.tocsc())
    for z in (0, 3, POSITIONS - 1):
        points = [p for per_flank in slots[z] for p in per_flank]
        flanks = [f for f, per_flank in zip(("drive", "coast"), slots[z]) for _ in per_flank]
        w = np.hstack(
            [
                contact_weight_vectors(
                    mesh,
                    pair.pinion,
                    f,
                    float(pair.load_rolls(p.line_of_action_distance)[0]),
                    p.pinion_tooth,
                    0.3 * pair.pinion.normal_module,
                )
                for f, p in zip(flanks, points)
            ]
        )
        w_q = fixed.central.transformation.T @ w
        full = w_q.T @ factor.solve(w_q)
        r = demo_rom.pinion.dofs[z]
        idx = demo_rom.pinion.interface[z][demo_rom.pinion.interface[z] >= 0] - 1
        reduced = np.linalg.inv(demo_rom.pinion.stiffness[z, 1:r, 1:r])[np.ix_(idx, idx)]
        assert np.abs(reduced - full).max() < 1e-8 * np.abs(full).max()


def test_first_ten_flexible_modes_match_the_full_fe_at_every_position(demo_rom):
    accuracy = demo_rom.accuracy()
    for body in ("pinion", "gear"):
        assert accuracy[body]["max_freq_error_pct"] <= 0.1
        assert accuracy[body]["min_mac"] >= 0.95
    assert demo_rom.coupled_dofs <= 500


def test_rigid_rotation_survives_a_whole_mesh_cycle_of_transfers(demo_rom):
    for body in (demo_rom.pinion, demo_rom.gear):
        q = start = body.rigid_coordinates[0]
        for z in range(len(demo_rom.positions)):
            q = body.transfer[z] @ q
            following = body.rigid_coordinates[(z + 1) % len(demo_rom.positions)]
            assert np.abs(q - following).max() < 1e-9  # every step, not only the cycle
            assert np.all(q[body.dofs[(z + 1) % len(demo_rom.positions)] :] == 0)  # dummy DoFs stay empty
        assert np.abs(q - start).max() < 1e-6 * np.abs(start).max()


def test_smooth_field_is_carried_through_a_cycle_unchanged(pinion_parts, demo_rom):
    """A body-frame field in every basis (rigid rotation plus low interior modes) comes back as
    the same physical field after N transfers, the last one onto the re-indexed basis Pi T_1."""
    pair, mesh, slots, ops, interfaces, aux = pinion_parts
    bases = [position_basis(ops, np.hstack([w, aux])) for w in interfaces]
    field = np.concatenate([ops.rigid_rotation, [1.0]]) * 1e-3
    field[:-1] += ops.modes[:, :6] @ np.array([1.0, -0.5, 0.3, 0.2, -0.1, 0.05]) * 1e-4
    weighted = lambda t: np.linalg.solve(t.T @ (ops.mass @ t), t.T @ (ops.mass @ field))
    q = weighted(bases[0].transformation)
    for z in range(POSITIONS):
        r = bases[z].transformation.shape[1]
        padded = np.zeros(demo_rom.pinion.size)
        padded[:r] = q
        q = (demo_rom.pinion.transfer[z] @ padded)[: bases[(z + 1) % POSITIONS].transformation.shape[1]]
    shifted_first = _shift_basis(bases[0].transformation, ops, demo_rom.pinion.tooth_shift)
    back = shifted_first @ q
    assert np.abs(back - field).max() < 1e-6 * np.abs(field).max()


def test_coupled_rom_static_solution_reproduces_the_ltca(demo_case, demo_rom):
    """With the tip-corner pairs (the demo at 60 N m loads them) and their gaps."""
    gaps, _ = slot_profile_gaps(demo_case, demo_rom)
    assert np.any(gaps > 0) and np.any((gaps > 0) & (demo_rom.slot_load[-1] > 0))
    for z in range(len(demo_rom.positions)):
        for l, torque in enumerate(demo_rom.torques):
            ste, force = rom_static_ste(demo_rom, z, torque, gaps)
            assert ste == pytest.approx(demo_rom.ste[l, z, 0], rel=1e-3)  # LTCA tables are splines


def test_tooth_shift_over_one_cycle(demo_rom):
    assert (demo_rom.pinion.tooth_shift, demo_rom.gear.tooth_shift) == (-1, 1)


def test_rom_file_round_trip_stale_and_corrupt(demo_case, demo_rom, tmp_path):
    path = save_rom(demo_rom, tmp_path / "rom.h5")
    again = load_rom(path, demo_rom.inputs_hash)
    assert again is not None and np.array_equal(again.pinion.transfer, demo_rom.pinion.transfer)
    assert again.summary()["dofs"] == demo_rom.summary()["dofs"]
    assert load_rom(path, "another-hash") is None  # stale: never silently used
    path.write_bytes(b"not an hdf5 file")
    assert load_rom(path, demo_rom.inputs_hash) is None
    assert rom_inputs_hash(demo_case, POSITIONS) == demo_rom.inputs_hash


def test_reduce_cli_json_and_cache(tmp_path, capsys):
    argv = ["reduce", str(CASES / "demo.toml"), "--positions", "4", "--json", "--mesh-dir", str(tmp_path)]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("positions", "build_s", "coupled_modes_Hz"):
        assert key in out
    assert set(out["dofs"]) == {"pinion", "gear", "coupled"}
    assert {"max_freq_error_pct", "min_mac"} <= set(out["accuracy"]["gear"])
    assert out["cached"] is False
    # holding the pinion hub adds the gear's whole inertia to the mesh mode: below the free pair's mode
    assert 0 < out["mesh_mode_Hz"]["min"] <= out["mesh_mode_Hz"]["mean"] < out["coupled_modes_Hz"][0]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["cached"] is True


def test_helical_pairs_are_refused(capsys):
    assert main(["reduce", str(CASES / "brake_helical.toml")]) == 2
    assert "helix_angle_deg" in capsys.readouterr().err


@pytest.mark.slow
def test_hcr_spur_rom_accuracy_and_size(hcr_case, tmp_path):
    rom = build_rom(hcr_case, 32, tmp_path)
    accuracy = rom.accuracy()
    for body in ("pinion", "gear"):
        assert accuracy[body]["max_freq_error_pct"] <= 0.1
        assert accuracy[body]["min_mac"] >= 0.95
    assert rom.coupled_dofs <= 500


def test_bearing_hubs_keep_accuracy_and_the_lateral_modes_the_mesh_does_not_drive(demo_case, tmp_path):
    """[rom] hub = "bearing": both hubs on the [lumped] radial bearing springs. The ROM still
    meets the modal accuracy bars against the full FE model on bearings; a lateral motion across
    the line of action does not compress the contacts, so each body's bearing-alone lateral mode
    (full FE, hub 'bearing') is a coupled mode of the pair to 1e-4 (the bodies' own inertial
    deformation couples it very weakly: 7e-6 seen), and the mesh-coupled lateral-torsional mode
    lies below both."""
    import dataclasses

    from nlrom.fe.body_model import body_modes

    case = dataclasses.replace(demo_case, rom=dataclasses.replace(demo_case.rom, hub="bearing"))
    rom = build_rom(case, 4, tmp_path)
    for body in ("pinion", "gear"):
        assert rom.accuracy()[body]["max_freq_error_pct"] <= 0.1 and rom.accuracy()[body]["min_mac"] >= 0.95
    coupled = rom.coupled_modes_Hz
    lateral = [body_modes(case, b, "bearing", 2, mesh_dir=tmp_path).frequencies_Hz[1] for b in ("pinion", "gear")]
    for f in lateral:
        assert np.abs(coupled / f - 1).min() < 1e-4
    assert coupled[0] < min(lateral)
    assert rom_inputs_hash(case, 4) != rom_inputs_hash(demo_case, 4)


def test_a_contact_setup_of_other_meshes_is_refused(demo_case, tmp_path):
    """``build_rom(..., setup=)`` takes the flank compliance computed already (nlrom.pipeline's
    stiffness study), and refuses one whose FE DoFs are not those of the case's meshes."""
    import dataclasses

    from nlrom.contact.ltca import contact_setup

    setup = contact_setup(demo_case, mesh_dir=tmp_path)
    other = dataclasses.replace(setup, full_fe_dofs=setup.full_fe_dofs + 2)
    with pytest.raises(ValueError, match="not of these meshes"):
        build_rom(demo_case, 2, tmp_path, setup=other)
