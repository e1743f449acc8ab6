"""Every kind of bad input gives a clear error naming the key, value and allowed range; the CLI
exits 2 with one line on stderr and leaves no output behind."""

import subprocess
import sys

import pytest

from nlrom.case import parse_case
from nlrom.errors import CaseError
from nlrom.cli import main
from nlrom.geometry import GeometryError, pair_geometry

from conftest import CASES

DEMO = (CASES / "demo.toml").read_text()


def edited(old, new, text=DEMO, count=1):
    assert old in text
    return text.replace(old, new, count)


CASE_ERRORS = [
    (
        "unknown key",
        edited("teeth = 20\n", "teeth = 20\ntooth_count = 20\n"),
        ["[pinion]", "tooth_count", "unknown key"],
    ),
    ("missing key", edited("teeth = 20\n", ""), ["[pinion]", "teeth", "missing", "[5, 2000]"]),
    ("wrong type", edited("teeth = 20\n", "teeth = 20.5\n"), ["[pinion]", "teeth = 20.5", "integer"]),
    ("out of range", edited("module_mm = 3.0\n", "module_mm = -3.0\n"), ["module_mm = -3.0", "(0, 100]"]),
    (
        "non-positive backlash",
        edited("backlash_um = 100.0", "backlash_um = 0.0"),
        ["[pair]", "backlash_um = 0.0", "(0, 5000]"],
    ),
    ("unknown section", DEMO + "\n[gears]\nx = 1\n", ["[gears]", "unknown section"]),
    (
        "web wider than face",
        edited("web_thickness_mm = 6.0", "web_thickness_mm = 16.0"),
        ["web_thickness_mm = 16", "face_width_mm = 10"],
    ),
    (
        "hub into the rim",
        edited("hub_diameter_mm = 26.0", "hub_diameter_mm = 46.0"),
        ["hub_diameter_mm = 46", "rim inner diameter"],
    ),
    (
        "mismatched module",
        edited("teeth = 30\nmodule_mm = 3.0", "teeth = 30\nmodule_mm = 2.0"),
        ["[gear] module_mm = 2", "must equal"],
    ),
    (
        "same hand",
        edited("[pinion]\n", "[pinion]\nhelix_angle_deg = 15.0\n").replace(
            "[gear]\n", "[gear]\nhelix_angle_deg = 15.0\n"
        ),
        ["helix_angle_deg = 15", "opposite hand"],
    ),
    (
        "speed table length",
        edited(
            'kind = "ramp"', 'kind = "table"\ntime_table_s = [0.0, 0.5]\nspeed_table_rpm = [1000.0, 2000.0, 3000.0]'
        ),
        ["[manoeuvre] speed_table_rpm", "3 values for 2 time_table_s", "one per time"],
    ),
    (
        "table times not increasing",
        edited(
            'kind = "ramp"',
            'kind = "table"\ntime_table_s = [0.0, 0.5, 0.4]\nspeed_table_rpm = [1000.0, 2000.0, 3000.0]',
        ),
        ["[manoeuvre] time_table_s = [0.0, 0.5, 0.4]", "strictly increasing"],
    ),
    (
        "speed table without kind table",
        edited('kind = "ramp"', 'kind = "ramp"\ntime_table_s = [0.0, 0.5]\nspeed_table_rpm = [1000.0, 2000.0]'),
        ["[manoeuvre] speed_table_rpm", "kind 'ramp'", "allowed with kind 'table'"],
    ),
    (
        "negative table torque",
        edited('kind = "ramp"', 'kind = "ramp"\ntime_table_s = [0.0, 0.5]\ntorque_table_Nm = [20.0, -5.0]'),
        ["torque_table_Nm", "-5"],
    ),
]

GEOMETRY_ERRORS = [
    (
        "undercut",
        edited(
            "dedendum_factor = 1.25\nrack_tip_radius_factor = 0.38",
            "dedendum_factor = 1.45\nrack_tip_radius_factor = 0.2",
        ),
        ["[pinion] profile_shift = 0", "undercuts", "profile_shift >="],
    ),
    (
        "pointed tip",
        edited("teeth = 20\n", "teeth = 20\nprofile_shift = 1.2\n"),
        ["[pinion]", "pointed tip", "0.2 m_n"],
    ),
    (
        "contact ratio below 1",
        DEMO.replace("addendum_factor = 1.0", "addendum_factor = 0.5"),
        ["contact ratio", "< 1", "addendum_factor"],
    ),
    (
        "interference",
        (CASES / "ev_helical.toml").read_text().replace("addendum_factor = 0.95", "addendum_factor = 1.0"),
        ["[gear] addendum_factor", "interference"],
    ),
    (
        "centre distance too small",
        edited("[pair]\n", "[pair]\ncentre_distance_mm = 74.0\n"),
        ["[pair] centre_distance_mm = 74", "interfere", "75.0000"],
    ),
]


@pytest.mark.parametrize("label, text, fragments", CASE_ERRORS, ids=[c[0] for c in CASE_ERRORS])
def test_case_errors_name_key_value_and_range(label, text, fragments):
    with pytest.raises(CaseError) as err:
        parse_case(text, "bad.toml")
    message = str(err.value)
    assert message.startswith("bad.toml: ")
    for fragment in fragments:
        assert fragment in message


@pytest.mark.parametrize("label, text, fragments", GEOMETRY_ERRORS, ids=[c[0] for c in GEOMETRY_ERRORS])
def test_impossible_geometry_is_refused(label, text, fragments):
    with pytest.raises(GeometryError) as err:
        pair_geometry(parse_case(text, "bad.toml"))
    assert str(err.value).startswith("bad.toml: ")  # the file first, as a bad key names it
    for fragment in fragments:
        assert fragment in str(err.value)


@pytest.mark.parametrize(
    "label, text, fragments", CASE_ERRORS + GEOMETRY_ERRORS, ids=[c[0] for c in CASE_ERRORS + GEOMETRY_ERRORS]
)
def test_cli_exits_2_with_one_line_and_leaves_no_mesh(tmp_path, capsys, label, text, fragments):
    case_file = tmp_path / "bad.toml"
    case_file.write_text(text)
    mesh_dir = tmp_path / "meshes"
    assert main(["mesh", str(case_file), "--mesh-dir", str(mesh_dir)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("nlrom mesh: error: ")
    assert not mesh_dir.exists() or not any(mesh_dir.rglob("*"))


def test_cli_error_has_no_traceback_in_a_real_process(tmp_path):
    case_file = tmp_path / "bad.toml"
    case_file.write_text(GEOMETRY_ERRORS[0][1])
    proc = subprocess.run(
        [sys.executable, "-m", "nlrom.cli", "geometry", str(case_file), "--json"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert "undercuts" in proc.stderr


def test_missing_case_file(capsys):
    assert main(["geometry", "no/such/case.toml"]) == 2
    assert "cannot read case file" in capsys.readouterr().err


def test_failed_mesh_leaves_no_files(tmp_path, monkeypatch, capsys):
    """A gmsh failure mid-way raises MeshError (exit 2) and writes nothing."""
    import nlrom.mesh as mesh_pkg
    from nlrom.mesh.sector import MeshError

    def failing(*args, **kwargs):
        raise MeshError("[mesh] gmsh failed to mesh the pinion sector: synthetic failure")

    monkeypatch.setattr(mesh_pkg, "mesh_sector", failing)
    mesh_dir = tmp_path / "meshes"
    assert main(["mesh", str(CASES / "demo.toml"), "--mesh-dir", str(mesh_dir)]) == 2
    assert "synthetic failure" in capsys.readouterr().err
    assert not any(p.is_file() for p in mesh_dir.rglob("*"))


@pytest.mark.parametrize(
    "argv, fragments",
    [
        (["--max-memory-GiB", "0", "geometry", "DEMO"], ["--max-memory-GiB", "0", "> 0 (GiB)"]),
        (["stiffness", "DEMO", "--positions", "1"], ["--positions", "1", "an integer 2 <= value <= 4096"]),
        (["stiffness", "DEMO", "--torque", "20", "nan"], ["--torque", "nan", "0 < value <= 1e+06 (N m)"]),
        (["campbell", "DEMO", "--harmonics", "0"], ["--harmonics", "0", "1 <= value <= 100"]),
        (["run", "DEMO", "--torque", "x"], ["--torque", "'x'", "a number 0 < value <= 1e+06 (N m)"]),
        (["modes", "DEMO", "--body", "gear", "--count", "0"], ["--count", "0", "1 <= value <= 500"]),
        (["lumped", "DEMO", "--study", "cloud", "--fluctuation", "0:1:3"], ["--fluctuation", "'0:1:3'", "< 1"]),
        (["lumped", "DEMO", "--study", "rms-map", "--torques-nm", "80,-1"], ["--torques-nm", "numbers > 0 (N m)"]),
        (["encoder", "x.csv", "--pinion-teeth", "3"], ["--pinion-teeth", "3", "5 <= value <= 2000"]),
    ],
)
def test_bad_option_values_are_refused_as_they_are_read(capsys, argv, fragments):
    """An option's value is checked by its argparse type (nlrom.cli.common): one line naming the
    option, the value and the allowed range, exit 2, before any work is done."""
    argv = [str(CASES / "demo.toml") if a == "DEMO" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and all(f in err[0] for f in fragments), err


def test_one_torque_rule_for_tables_and_runs():
    """study_torques: the torques given win; a stiffness table spans [contact], else [manoeuvre],
    else the ends of the torque table; a run takes the first of [manoeuvre], else [contact];
    no torque anywhere is one error naming the keys."""
    from nlrom.case import study_torques
    from nlrom.errors import NlromInputError

    demo = parse_case(DEMO, "demo.toml")  # [contact] 20, 60; [manoeuvre] 20
    assert study_torques(demo, purpose="table") == (20.0, 60.0)
    assert study_torques(demo, purpose="run") == (20.0,)
    assert study_torques(demo, [30.0, 40.0], purpose="table") == (30.0, 40.0)
    assert study_torques(demo, 30.0, purpose="run") == (30.0,)
    contact_only = parse_case(edited("torques_Nm = [20.0]\n", "torques_Nm = []\n"), "c.toml")
    assert study_torques(contact_only, purpose="run") == (20.0,)
    table = parse_case(
        edited(
            "torques_Nm = [20.0, 60.0]\n",
            "torques_Nm = []\n",
            edited("torques_Nm = [20.0]\n", "time_table_s = [0.0, 0.5]\ntorque_table_Nm = [40.0, 30.0]\n"),
        ),
        "t.toml",
    )
    assert study_torques(table, purpose="table") == (30.0, 40.0)
    none = parse_case(
        edited("torques_Nm = [20.0, 60.0]\n", "torques_Nm = []\n", edited("torques_Nm = [20.0]\n", "")), "none.toml"
    )
    for purpose in ("table", "run"):
        with pytest.raises(
            NlromInputError, match=r"\[manoeuvre\] torques_Nm or \[contact\] torques_Nm|torque_table_Nm"
        ):
            study_torques(none, purpose=purpose)
    for bad in (-5.0, float("nan"), [20.0, 0.0]):
        with pytest.raises(NlromInputError, match="--torque"):
            study_torques(demo, bad, purpose="table")
