"""Coupled-pair modes expanded to both meshes, and the contact view of one ROM position
(``nlrom modes --coupled``, ``nlrom contact-view``), on the demo case at 4 positions."""

import json
import math

import numpy as np
import pytest
from PIL import Image

from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.cli import main
from nlrom.contact.compliance import contact_weight_vectors
from nlrom.reduction.rom import coupled_matrices, coupled_modes, reduced_model
from nlrom.reduction.views import BODIES, contact_view, coupled_mode_shapes

from conftest import CASES

POSITIONS = 4
POSITION = 1
COUNT = 3
DEMO = str(CASES / "demo.toml")


@pytest.fixture(scope="module")
def mesh_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("view_meshes")


@pytest.fixture(scope="module")
def demo_case():
    return load_case(CASES / "demo.toml")


@pytest.fixture(scope="module")
def rom(demo_case, mesh_dir):
    return reduced_model(demo_case, POSITIONS, mesh_dir)[0]  # saved: the CLI calls below load it


@pytest.fixture(scope="module")
def shapes(demo_case, rom, mesh_dir):
    return coupled_mode_shapes(demo_case, rom, POSITION, COUNT, mesh_dir)


def distinct_colours(path) -> int:
    return len(Image.open(path).convert("RGB").getcolors(maxcolors=1 << 24))


def test_coupled_frequencies_are_the_rom_eigenpairs(rom, shapes):
    expected = coupled_modes(rom, POSITION, 0, COUNT)
    assert np.allclose(shapes.frequencies_Hz, expected, rtol=1e-12)
    k, m = coupled_matrices(rom, POSITION)
    keep = np.concatenate([np.arange(rom.pinion.dofs[POSITION]), rom.pinion.size + np.arange(rom.gear.dofs[POSITION])])
    k, m = k[np.ix_(keep, keep)], m[np.ix_(keep, keep)]
    for f, v in zip(shapes.frequencies_Hz, shapes.modes.vectors):
        omega2 = (2 * math.pi * f) ** 2
        assert np.abs(k @ v - omega2 * (m @ v)).max() < 1e-8 * omega2 * np.abs(m @ v).max()


def test_expanded_mode_reproduces_the_rom_coordinates(rom, shapes):
    """Pair frame: the bore of each body turns rigidly by the mode's theta entry (both
    counter-clockwise, the gear's FE theta being counter-clockwise in its own frame), and the
    strip-weighted normal displacement of every contact slot is the ROM's slot coordinate."""
    bodies, placement = shapes.bodies, shapes.bodies.placement
    pair = placement.pair
    for k in range(COUNT):
        for b, name in enumerate(BODIES):
            q = shapes.modes.split(k)[b]
            central = bodies.operators[name].free_model.central
            arm = shapes.points[name][central.bore_nodes] - placement.centre(name)
            u = shapes.displacements[name][k][central.bore_nodes]
            theta = (arm[:, 0] * u[:, 1] - arm[:, 1] * u[:, 0]) / np.einsum("ij,ij->i", arm, arm)
            assert np.abs(theta - q[0]).max() < 1e-9 * abs(q[0])
            # body-local field: turn the pair-frame one back
            angle = placement.pinion_angle if name == "pinion" else math.pi - placement.gear_angle
            c, s = math.cos(angle), math.sin(angle)
            local = shapes.displacements[name][k] @ np.array([[c, -s], [s, c]])
            interface = getattr(rom, name).interface[POSITION]
            for f, (flank, points) in enumerate(zip(("drive", "coast"), bodies.slots)):
                for slot, p in enumerate(points):
                    tooth = p.pinion_tooth if name == "pinion" else p.gear_tooth
                    roll = float(pair.load_rolls(p.line_of_action_distance)[0 if name == "pinion" else 1])
                    w = contact_weight_vectors(
                        bodies.meshes[name], getattr(pair, name), flank, roll, tooth, rom.strip_half_width
                    )[:, 0]
                    slot_coordinate = q[interface[f, slot]]
                    assert w @ local.ravel() == pytest.approx(slot_coordinate, rel=1e-9, abs=1e-12 * np.abs(q).max())


def test_rigid_pair_rotation_is_the_dropped_mode(rom, shapes):
    """theta_p r_bp + theta_g r_bg = 0 (DTE = 0): the lowest eigenvector, excluded from the
    reported modes, is that motion; the reported modes are mass-orthogonal to it. Not exact:
    a strip clipped at a tip has a lever arm slightly off r_b, so the 'rigid' mode has a small
    frequency (18 Hz here against 7.5 kHz for the first flexible mode)."""
    z, n_p, n_g = POSITION, rom.pinion.dofs[POSITION], rom.gear.dofs[POSITION]
    rigid = np.concatenate(
        [
            rom.pinion.rigid_coordinates[z][:n_p],
            -rom.base_radius_pinion / rom.base_radius_gear * rom.gear.rigid_coordinates[z][:n_g],
        ]
    )
    _, m = coupled_matrices(rom, z)
    keep = np.concatenate([np.arange(n_p), rom.pinion.size + np.arange(n_g)])
    m = m[np.ix_(keep, keep)]
    norm = math.sqrt(rigid @ m @ rigid)
    dropped = shapes.modes.rigid_vector
    assert (dropped @ m @ rigid) ** 2 / norm**2 > 0.9999
    assert dropped[0] * rom.base_radius_pinion + dropped[n_p] * rom.base_radius_gear == pytest.approx(
        0.0, abs=1e-2 * abs(dropped[0]) * rom.base_radius_pinion
    )
    assert shapes.modes.rigid_frequency_Hz < 0.01 * shapes.frequencies_Hz[0]
    assert np.abs(shapes.modes.vectors @ m @ rigid).max() < 1e-2 * norm


def test_modes_coupled_cli_json_and_pngs(rom, mesh_dir, tmp_path, capsys):
    argv = [
        "modes",
        DEMO,
        "--coupled",
        "--positions",
        str(POSITIONS),
        "--position",
        str(POSITION),
        "--count",
        "2",
        "--png",
        str(tmp_path),
        "--json",
        "--mesh-dir",
        str(mesh_dir),
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["position"] == POSITION
    assert np.allclose(out["coupled_modes_Hz"], coupled_modes(rom, POSITION, 0, 2), rtol=1e-12)
    assert len(out["png"]) == 2
    for path in out["png"]:
        assert distinct_colours(path) > 200  # a colour-mapped field, not a blank frame


def test_contact_view_springs_nodes_and_pictures(demo_case, rom, mesh_dir, tmp_path, capsys):
    view = contact_view(demo_case, rom, 2, mesh_dir)
    active = np.isfinite(rom.slot_roll[2])
    assert len(view.springs) == active.sum()
    for spring in view.springs:
        f = ("drive", "coast").index(spring.flank)
        assert spring.stiffness == rom.contact_stiffness[0, 2, f, spring.slot]
        # a spring wherever the LTCA loads the pair (a tip-corner pair apart at this load has none)
        assert (spring.stiffness > 0) == (rom.slot_load[0, 2, f, spring.slot] > 0)
        for name in BODIES:
            # both bodies placed in the pair frame: their loaded strips meet at the contact point
            assert np.hypot(*(spring.strip_points[name] - spring.point)) < 2 * rom.strip_half_width
            flank_nodes = view.meshes[name].node_groups[f"{spring.flank}_flank"]
            assert np.isin(spring.strip_nodes[name], flank_nodes).all()
    for name in BODIES:
        assert np.array_equal(view.auxiliary_nodes[name], getattr(rom, name).auxiliary_nodes)

    argv = [
        "contact-view",
        DEMO,
        "--positions",
        str(POSITIONS),
        "--position",
        "2",
        "--png",
        str(tmp_path),
        "--json",
        "--mesh-dir",
        str(mesh_dir),
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert [s["stiffness_N_per_m"] for s in out["springs"]] == [s.stiffness for s in view.springs]
    assert len(out["png"]) == 2  # whole pair and zoom on the mesh zone
    for path in out["png"]:
        assert distinct_colours(path) > 200


def test_bad_input(rom, mesh_dir, tmp_path, capsys, monkeypatch):
    assert main(["modes", DEMO]) == 2
    assert "--body" in capsys.readouterr().err
    argv = [
        "contact-view",
        DEMO,
        "--positions",
        str(POSITIONS),
        "--position",
        str(POSITIONS),
        "--png",
        str(tmp_path / "out"),
        "--mesh-dir",
        str(mesh_dir),
    ]
    assert main(argv) == 2
    assert "--position" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    import nlrom.reduction.views as views

    def rebuild(*args, **kwargs):  # the bases are the work a bad count or position must not start
        pytest.fail("the bases were rebuilt before the input was checked")

    monkeypatch.setattr(views, "position_bodies", rebuild)
    with pytest.raises(NlromInputError, match="--count"):
        coupled_mode_shapes(load_case(CASES / "demo.toml"), rom, 0, 0, mesh_dir)
    with pytest.raises(NlromInputError, match="--position"):
        coupled_mode_shapes(load_case(CASES / "demo.toml"), rom, POSITIONS, 3, mesh_dir)
