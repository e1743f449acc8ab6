"""The 3D loaded tooth contact: face compliance tables of the tet10 bodies, the LTCA over face
strips against the 2D plane rule and the slice model (misalignment, crowning), the web offset,
and the 3D ``nlrom stiffness``."""

import dataclasses
import json

import numpy as np
import pytest

from nlrom.case import load_case, parse_case
from nlrom.errors import CaseError
from nlrom.cli import main
from nlrom.contact.ltca import contact_setup, ltca
from nlrom.contact.study import mesh_stiffness_study
from nlrom.fe.solver import pardiso_available
from nlrom.mesh import body_meshes
from nlrom.mesh.body import region_intervals
from nlrom.io.mesh import REGIONS

from conftest import CASES

SMALL = CASES / "validation" / "small_3d_17_23.toml"
#: the small solid pair coarsened for the default test run (228,096 FE DoFs in 3D, 10 face strips);
#: the 2D / 3D relation is the same as at the file's sizes (docs/contact.md)
COARSE = {"flank_element_size": 1.5e-3, "body_element_size": 6e-3}
TORQUE = 30.0
needs_pardiso = pytest.mark.skipif(not pardiso_available(), reason="3D bodies need pypardiso; SuperLU takes minutes")


def small_case(dim, **mesh):
    case = load_case(SMALL)
    return dataclasses.replace(case, mesh=dataclasses.replace(case.mesh, dim=dim, **COARSE, **mesh))


@pytest.fixture(scope="module")
def setup_3d(tmp_path_factory):
    return contact_setup(small_case(3), stations=12, mesh_dir=tmp_path_factory.mktemp("meshes3d"))


@needs_pardiso
def test_3d_ltca_agrees_with_2d_as_the_plane_rule_predicts(setup_3d, tmp_path):
    """Thick web, b/m = 5: the generalised 2D model's mesh stiffness within 3 % of 3D over the
    cycle, 3D between the plane-stress and plane-strain bounds; the single-pair stiffness within
    5 % (the rule of the mesh-stiffness issue, docs/contact.md)."""
    three = mesh_stiffness_study(small_case(3), [TORQUE], positions=8, setup=setup_3d)
    k3 = three.drive.secant_stiffness[0].mean()
    assert three.dim == 3 and three.drive.face_load.shape[-1] == len(setup_3d.slices) == 10
    two = {}
    for model in ("generalised", "stress", "strain"):
        case = small_case(2, plane_model=model)
        meshes = {k: r.body for k, r in body_meshes(case, 2, tmp_path).items()}
        two[model] = mesh_stiffness_study(case, [TORQUE], positions=8, setup=contact_setup(case, meshes))
    k2 = {m: s.drive.secant_stiffness[0].mean() for m, s in two.items()}
    assert k2["generalised"] == pytest.approx(k3, rel=0.03)
    assert k2["stress"] < k3 < k2["strain"]
    single = {m: s.single_pair["drive", 0][0] for m, s in two.items()}
    assert single["generalised"] == pytest.approx(three.single_pair["drive", 0][0], rel=0.05)
    # aligned, uncrowned: the load per width is nearly uniform across the face (solid body)
    q = three.summary()[0]["drive"]
    assert q["loaded_face_share_min"] == 1.0 and q["face_load_factor"] < 1.15


@needs_pardiso
def test_misalignment_moves_the_load_to_one_face_end_and_raises_the_ste_as_the_slice_model(setup_3d):
    """Slice model (independent slices of the aligned mesh stiffness per width c', gap
    gamma (b/2 - z)): in full contact the rigid approach rises by gamma b / 2, exactly for a linear
    face compliance symmetric about mid-face; in partial contact the slices give
    delta = sqrt(2 gamma b delta_0), which the 3D tooth undercuts by spreading the load across
    the face (docs/contact.md)."""
    b = setup_3d.pair.face_width
    aligned = ltca(setup_3d, [TORQUE], 8).ste[0]
    small = 200e-6  # gamma b = 3 um, below the aligned approach of 4.4..6.6 um: full contact
    tilted = ltca(dataclasses.replace(setup_3d, misalignment=small), [TORQUE], 8)
    assert tilted.ste[0] - aligned == pytest.approx(np.full(8, small * b / 2), rel=0.02)
    pair = np.nanargmax(tilted.pair_loads[0], axis=1)
    q = tilted.face_load[0, np.arange(8), pair]  # (positions, strips) of the most loaded pair
    assert np.all(np.diff(q, axis=1) > 0)  # rising towards the +z end
    coast = ltca(dataclasses.replace(setup_3d, misalignment=small), [TORQUE], 8, "coast")
    q = coast.face_load[0, np.arange(8), np.nanargmax(coast.pair_loads[0], axis=1)]
    assert np.all(np.diff(q, axis=1) < 0)  # the coast flanks' gap opens the other way
    large = 1333e-6  # gamma b = 20 um: partial contact
    tilted = ltca(dataclasses.replace(setup_3d, misalignment=large), [TORQUE], 8)
    slices = np.sqrt(2 * large * b * aligned)
    assert np.all(tilted.ste[0] < slices) and np.all(tilted.ste[0] > 0.85 * slices)
    q = tilted.face_load[0, np.arange(8), np.nanargmax(tilted.pair_loads[0], axis=1)]
    assert np.all(q[:, :3] == 0) and np.all(q[:, -1] > 2 * TORQUE / setup_3d.pair.pinion.base_radius / b)


@needs_pardiso
def test_lead_crowning_narrows_the_contact_at_low_torque_and_the_stiffness_rises_with_torque(setup_3d):
    torques = [5.0, 30.0, 100.0]
    crowned = ltca(dataclasses.replace(setup_3d, lead_crowning=20e-6), torques, 8)
    plain = ltca(setup_3d, torques, 8)
    rows = np.arange(8)
    share = []
    for l in range(len(torques)):
        q = crowned.face_load[l, rows, np.nanargmax(crowned.pair_loads[l], axis=1)]
        share.append((q > 0).mean(axis=1).min())
        middle = q[:, len(setup_3d.slices) // 2 - 1 : len(setup_3d.slices) // 2 + 1].mean(axis=1)
        assert np.all(middle >= q.max(axis=1) * 0.95)  # the peak load sits at mid-face
    assert share[0] <= 0.4 and share[0] < share[1] < share[2]
    k = crowned.secant_stiffness.mean(axis=1)
    assert k[0] < k[1] < k[2] and k[0] < 0.6 * plain.secant_stiffness[0].mean()
    assert np.all(crowned.secant_stiffness < plain.secant_stiffness)


@needs_pardiso
def test_contact_masters_per_line_follow_the_load_distribution_and_hold_the_tilt(setup_3d):
    """The rule of nlrom.contact.face_groups: the static STE alone asks one master per contact
    line for the aligned solid pair and more where the load varies across the face; one master
    holds no mesh tilt stiffness (100 % off), so the aligned pair gets more for the tilt. The
    chosen grouping is within 1 % (STE) and 10 % (tilt) of all strips, every coarser one
    outside one of them; grouping all strips singly changes nothing."""
    from nlrom.contact.face_groups import group_strips, masters_per_contact_line

    torques = [5.0, 30.0, 100.0]
    assert ltca(group_strips(setup_3d, 10), torques, 4).ste == pytest.approx(ltca(setup_3d, torques, 4).ste, rel=1e-12)
    counts, static = {}, {}
    for label, setup in (
        ("aligned", setup_3d),
        ("misaligned", dataclasses.replace(setup_3d, misalignment=200e-6)),
        ("crowned", dataclasses.replace(setup_3d, lead_crowning=20e-6)),
    ):
        rule = masters_per_contact_line(setup, torques, positions=4)
        errors, tilt = rule["ste_error_pct"], rule["tilt_error_pct"]
        counts[label] = n = rule["per_line"]
        static[label] = min(g for g, e in errors.items() if e <= 1.0)
        assert tilt[1] == pytest.approx(100.0)
        assert errors[n] <= 1.0 and tilt[n] <= 10.0
        assert all(errors[g] > 1.0 or tilt[g] > 10.0 for g in errors if g < n)
    assert static == {"aligned": 1, "misaligned": 5, "crowned": 10}  # the static STE part alone
    assert counts == {"aligned": 5, "misaligned": 10, "crowned": 10}  # aligned: 2 groups miss the tilt by 13 %


@needs_pardiso
def test_mesh_tilt_stiffness_is_the_moment_of_a_rigid_tilt_and_its_closed_form(setup_3d):
    """k_psi of the LTCA (nlrom.contact.ltca.tilt_stiffness) against a second method: the
    change of the moment sum z F of the face loads under a small lead slope gamma (a rigid tilt
    of the gear, the torque held), central differences; and the closed form of a line of
    uniform, uncoupled strips, k b^2 / 12 (1 - 1 / S^2)."""
    from nlrom.contact.ltca import tilt_stiffness
    from nlrom.contact.unilateral import solve_unilateral

    torque, slope = 30.0, 2e-8
    widths = np.diff(setup_3d.strip_edges)

    def moment(gamma):
        result = ltca(dataclasses.replace(setup_3d, misalignment=gamma), [torque], 4)
        return np.nansum(result.face_load[0] * widths * setup_3d.slices, axis=(1, 2)), result

    plus, minus = moment(slope)[0], moment(-slope)[0]
    centre = moment(0.0)[1]
    assert np.all(centre.tilt_stiffness > 0)
    assert (plus - minus) / (2 * slope) == pytest.approx(centre.tilt_stiffness[0], rel=2e-3)
    # uniform uncoupled strips of stiffness k_s at centres z_s: sum k_s z_s^2
    strips, face, k_strip = 8, 0.02, 1e8
    z = (np.arange(strips) + 0.5) * face / strips - face / 2
    _, _, k = solve_unilateral(
        np.eye(strips) / k_strip, np.zeros(strips), np.full(strips, 0.01), np.full(strips, 1e3), 100.0,
        setup_3d.law, np.full(strips, 0.05),
    )  # fmt: skip
    local = 1.0 / np.diag(k)  # the local law's tangent in series with 1 / k_strip
    assert np.allclose(local, local[0]) and local[0] > 1.0 / k_strip
    line = strips / local[0]
    assert tilt_stiffness(k, np.full(strips, 0.05), z) == pytest.approx(
        line * face**2 / 12 * (1 - 1 / strips**2), rel=1e-12
    )


def test_web_offset_moves_the_web_and_is_refused_where_it_cannot_act(tmp_path, capsys):
    text = SMALL.read_text().replace(
        "web_thickness_mm = 15.0\nbore_diameter_mm = 30.0",
        "web_thickness_mm = 5.0\nbore_diameter_mm = 30.0\nweb_offset_mm = 4.0",
    )
    case = parse_case(text, "offset.toml")
    assert region_intervals(case.gear)["web"] == pytest.approx((1.5e-3, 6.5e-3))
    three = dataclasses.replace(
        case, mesh=dataclasses.replace(case.mesh, dim=3, flank_element_size=3e-3, body_element_size=8e-3)
    )
    body = body_meshes(three, 3, tmp_path)["gear"].body
    web = body.element_region == REGIONS["web"]
    z = body.nodes[body.elements[web, :4], 2]
    assert z.min() == pytest.approx(1.5e-3) and z.max() == pytest.approx(6.5e-3)
    with pytest.raises(CaseError, match="web_offset_mm"):
        parse_case(text.replace("web_offset_mm = 4.0", "web_offset_mm = 6.0"), "offset.toml")
    path = tmp_path / "offset.toml"
    path.write_text(text)
    assert main(["mesh", str(path), "--mesh-dir", str(tmp_path)]) == 2
    assert "web_offset_mm" in capsys.readouterr().err


def test_contact_masters_given_where_they_cannot_apply_are_refused_before_any_work(tmp_path, capsys):
    """``[rom] contact_masters_per_line``: in 3D a divisor of the face strips (10 here), in 2D
    0 or 1; otherwise exit 2, one line naming the key and the allowed values, nothing meshed."""
    text = SMALL.read_text().replace("[mesh]\n", "[mesh]\ndim = 3\n")
    rom = "[rom]\ncontact_masters_per_line = {}\n\n[contact]\n"
    cases = {
        "3d": (text.replace("[contact]\n", rom.format(3)), "1, 2, 5, 10"),
        "2d": (SMALL.read_text().replace("[contact]\n", rom.format(2)), "0 or 1"),
    }
    for label, (body, allowed) in cases.items():
        path = tmp_path / f"{label}.toml"
        path.write_text(body)
        for verb in ("stiffness", "reduce"):
            assert main([verb, str(path), "--mesh-dir", str(tmp_path / label)]) == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and "contact_masters_per_line" in err[0] and allowed in err[0], (label, err)
            assert not (tmp_path / label).exists()


def test_what_the_3d_ltca_does_not_take_is_refused(tmp_path, capsys):
    """Helical 3D bodies, slices on 3D bodies and a misalignment on 2D bodies: exit 2, one line
    naming the key, before any meshing."""
    text = SMALL.read_text()
    cases = {
        "helix_angle_deg": text.replace("teeth = 17\n", "teeth = 17\nhelix_angle_deg = 15.0\n")
        .replace("teeth = 23\n", "teeth = 23\nhelix_angle_deg = -15.0\n")
        .replace("[mesh]\n", "[mesh]\ndim = 3\n"),
        "slices": text.replace("[mesh]\n", "[mesh]\ndim = 3\n").replace("[contact]\n", "[contact]\nslices = 4\n"),
        "misalignment_urad": text.replace("[contact]\n", "[contact]\nmisalignment_urad = 100.0\n"),
    }
    for key, body in cases.items():
        path = tmp_path / f"{key}.toml"
        path.write_text(body)
        assert main(["stiffness", str(path), "--mesh-dir", str(tmp_path / key)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and key in err[0], (key, err)
        assert not (tmp_path / key).exists() or key == "misalignment_urad"


@needs_pardiso
def test_3d_stiffness_cli_reports_the_face_and_draws_the_load_intensity(tmp_path, capsys):
    text = SMALL.read_text().replace(
        "flank_element_size_mm = 1.0\nbody_element_size_mm = 5.0\naxial_element_size_mm = 3.0",
        "dim = 3\nflank_element_size_mm = 2.5\nbody_element_size_mm = 8.0\naxial_element_size_mm = 7.5",
    )
    path = tmp_path / "small3d.toml"
    path.write_text(text.replace("[contact]\n", "[contact]\nlead_crowning_um = 10.0\n"))
    code = main(
        [
            "stiffness",
            str(path),
            "--json",
            "--png",
            str(tmp_path / "png"),
            "--mesh-dir",
            str(tmp_path),
            "--positions",
            "4",
        ]
    )
    out, err = capsys.readouterr()
    assert code == 0 and "3D flank compliance" in err and "GiB peak" in err
    entry = json.loads(out)[0]
    meshes = body_meshes(load_case(path), 3, tmp_path)
    assert entry["dim"] == 3 and entry["full_fe_dofs"] == sum(3 * len(r.body.nodes) for r in meshes.values())
    drive = entry["drive"]
    assert len(drive["face_strips_mm"]) == 4 and drive["face_load_factor"] > 1.0
    errors = entry["contact_masters_ste_error_pct"]  # the rule: the first grouping within 1 %
    assert errors[str(entry["contact_masters_per_line"])] <= 1.0 and all(e > 1.0 for e in list(errors.values())[:-1])
    loads = np.array(
        [[q if q is not None else np.nan for q in pair] for pos in drive["face_load_N_per_mm"] for pair in pos]
    )
    assert np.all(np.isnan(loads) | (loads >= 0)) and np.nanmax(loads) > 0
    assert (tmp_path / "png" / "small_3d_17_23_load_intensity.png").stat().st_size > 10_000
    # the work estimate refuses before any assembly when it exceeds the memory limit (meshes cached)
    code = main(["--max-memory-GiB", "0.6", "stiffness", str(path), "--mesh-dir", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "GiB" in err[0] and "axial_element_size_mm" in err[0], err


@needs_pardiso
@pytest.mark.slow  # its own 3D meshes: 30 s
def test_a_web_off_mid_face_draws_the_load_towards_its_side(tmp_path):
    """A 5 mm gear web under the 15 mm face: centred, the load per width is symmetric about
    mid-face; moved by 4 mm to +z, the rim is stiffer on that side and the load follows it."""
    text = SMALL.read_text().replace(
        "web_thickness_mm = 15.0\nbore_diameter_mm = 30.0", "web_thickness_mm = 5.0\nbore_diameter_mm = 30.0"
    )
    centroid = {}
    for offset in (0.0, 4.0):
        case = parse_case(
            text.replace("bore_diameter_mm = 30.0", f"bore_diameter_mm = 30.0\nweb_offset_mm = {offset}"), "web.toml"
        )
        case = dataclasses.replace(
            case,
            mesh=dataclasses.replace(
                case.mesh, dim=3, flank_element_size=2.5e-3, body_element_size=8e-3, axial_element_size=5e-3
            ),
        )
        setup = contact_setup(case, stations=8, mesh_dir=tmp_path / f"web{offset:g}")
        result = ltca(setup, [TORQUE], 4)
        q = np.nansum(result.face_load[0], axis=1).mean(axis=0)  # mean over the cycle of the mesh's load per width
        centroid[offset] = float((q * setup.slices).sum() / q.sum())
        if offset == 0.0:
            assert q == pytest.approx(q[::-1], rel=0.02)  # symmetric (the mesh's diagonals are not)
    b = setup.pair.face_width
    assert abs(centroid[0.0]) < 0.005 * b and centroid[4.0] > 0.04 * b  # 0.0006 b and 0.073 b measured
