"""CLI verbs print the quantities the issues name, in the shape other tools read."""

import json

import pytest

from nlrom.cli import main

from conftest import CASES


def run_json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_geometry_json_shape_and_values(capsys):
    out = run_json(capsys, "geometry", str(CASES / "hcr_spur.toml"), "--json")
    for body in ("pinion", "gear"):
        assert {"base_radius_mm", "pitch_radius_mm", "tip_radius_mm", "root_radius_mm"} <= set(out[body])
    assert {"centre_distance_mm", "working_pressure_angle_deg", "transverse_contact_ratio", "overlap_ratio"} <= set(
        out["pair"]
    )
    assert out["pinion"]["base_radius_mm"] == pytest.approx(29.60, abs=0.02)
    assert out["gear"]["base_radius_mm"] == pytest.approx(100.07, abs=0.02)
    assert out["pair"]["transverse_contact_ratio"] == pytest.approx(2.12, abs=0.01)
    assert out["pair"]["centre_distance_mm"] == pytest.approx(138.0, abs=1e-9)


def test_every_case_file_builds(capsys):
    for case_file in sorted(CASES.glob("*.toml")):
        out = run_json(capsys, "geometry", str(case_file), "--json")
        assert out["pair"]["transverse_contact_ratio"] >= 1


def test_mesh_json_reports_each_body(tmp_path, capsys):
    out = run_json(capsys, "mesh", str(CASES / "demo.toml"), "--mesh-dir", str(tmp_path), "--json", "--format", "inp")
    for body in ("pinion", "gear"):
        o = out[body]
        assert o["element_type"] == "tri6" and o["dofs"] == 2 * o["nodes"]
        assert 0.2 < o["min_quality"] <= 1
        assert [f.rsplit(".", 1)[1] for f in o["files"]] == ["msh", "vtu", "inp"]
        assert all((tmp_path / "demo").joinpath(f.rsplit("/", 1)[1]).stat().st_size > 0 for f in o["files"])


def test_public_api_names_resolve():
    import nlrom

    for name in nlrom.__all__:
        assert getattr(nlrom, name) is not None
    assert nlrom.pair_geometry(nlrom.load_case(CASES / "demo.toml")).transverse_contact_ratio > 1
