"""FE models of the gear bodies: mass and inertia vs the geometry, hub conditions, convergence."""

import dataclasses
import json
import math

import numpy as np
import pytest

from nlrom.case import load_case
from nlrom.cli import main
from nlrom.fe.body_model import body_model, body_modes
from nlrom.fe.modal import modal_assurance_criterion, polar_moment_of_inertia, total_mass
from nlrom.geometry import pair_geometry, tooth_profile
from nlrom.mesh import build_body_mesh

from conftest import CASES


def geometric_mass_and_inertia(case, pair, name):
    """rho int t dA and rho int t r^2 dA from the blank radii and the tooth outline theta(r)."""
    gear, spec = getattr(pair, name), case.gears()[name]
    rho = case.material.density
    r_rim, r_hub, r_bore = gear.root_radius - spec.rim_thickness, spec.hub_diameter / 2, spec.bore_diameter / 2
    profile = tooth_profile(gear, 4000)
    r_fillet = np.hypot(*profile.fillet.T)
    theta_fillet = np.arctan2(profile.fillet[:, 1], profile.fillet[:, 0])
    r_flank = np.linspace(gear.form_radius, gear.tip_radius, 20001)
    theta_flank = gear.half_angle_at(r_flank)

    def tooth(power):  # int over the tooth above the root circle of r^power dA
        return np.trapezoid(2 * theta_fillet * r_fillet ** (power + 1), r_fillet) + np.trapezoid(
            2 * theta_flank * r_flank ** (power + 1), r_flank
        )

    def ring(r_in, r_out, power):
        return 2 * math.pi * (r_out ** (power + 2) - r_in ** (power + 2)) / (power + 2)

    mass = rho * (
        spec.hub_width * ring(r_bore, r_hub, 0)
        + spec.web_thickness * ring(r_hub, r_rim, 0)
        + spec.face_width * (ring(r_rim, gear.root_radius, 0) + gear.teeth * tooth(0))
    )
    inertia = rho * (
        spec.hub_width * ring(r_bore, r_hub, 2)
        + spec.web_thickness * ring(r_hub, r_rim, 2)
        + spec.face_width * (ring(r_rim, gear.root_radius, 2) + gear.teeth * tooth(2))
    )
    return mass, inertia


@pytest.mark.parametrize("name", ["pinion", "gear"])
def test_hcr_spur_mass_and_polar_inertia_match_geometry(hcr_case, hcr_pair, name):
    model = body_model(hcr_case, name, mesh=build_body_mesh(hcr_case, hcr_pair, name, 2))
    mass, inertia = geometric_mass_and_inertia(hcr_case, hcr_pair, name)
    assert total_mass(model.mass, model.mesh.nodes) == pytest.approx(mass, rel=1e-3)
    assert polar_moment_of_inertia(model.mass, model.mesh.nodes, np.zeros(2)) == pytest.approx(inertia, rel=1e-3)


def test_3d_mass_matches_2d_region_thickness_model():
    case = load_case(CASES / "demo.toml")
    pair = pair_geometry(case)
    mass, inertia = geometric_mass_and_inertia(case, pair, "gear")
    model = body_model(case, "gear", mesh=build_body_mesh(case, pair, "gear", 3))
    assert total_mass(model.mass, model.mesh.nodes) == pytest.approx(mass, rel=1e-3)
    assert polar_moment_of_inertia(model.mass, model.mesh.nodes, np.zeros(3)) == pytest.approx(inertia, rel=1e-3)


def test_free_rotation_gives_exactly_one_rigid_rotation(hcr_case, hcr_pair):
    mesh = build_body_mesh(hcr_case, hcr_pair, "pinion", 2)
    free = body_modes(hcr_case, "pinion", "free-rotation", count=4, mesh=mesh)
    scale = free.frequencies_Hz[1]
    assert free.frequencies_Hz[0] < 1e-6 * scale  # numerically zero
    assert free.frequencies_Hz[1] > 1e3  # the next one is elastic (kHz)
    rotation = np.column_stack([-mesh.nodes[:, 1], mesh.nodes[:, 0]]).ravel()
    mac = modal_assurance_criterion(free.nodal_modes[0].ravel(), rotation)
    assert mac.item() > 1 - 1e-9
    fixed = body_modes(hcr_case, "pinion", "fixed", count=2, mesh=mesh)
    assert fixed.frequencies_Hz[0] > 1e3  # no rigid mode with the hub held
    # holding the rotation stiffens: interlacing, the fixed lowest mode lies above the free rigid one
    assert fixed.frequencies_Hz[0] <= free.frequencies_Hz[2] * (1 + 1e-9)


def test_bearing_springs_give_rigid_translation_modes(hcr_case, hcr_pair):
    """Soft bearings: two translation modes at sqrt(k / m) / 2 pi, rotation still free."""
    soft = 1e5
    lumped = dataclasses.replace(hcr_case.lumped, pinion_radial_bearing_stiffness=soft)
    case = dataclasses.replace(hcr_case, lumped=lumped)
    mesh = build_body_mesh(case, hcr_pair, "pinion", 2)
    modes = body_modes(case, "pinion", "bearing", count=3, mesh=mesh)
    expected = math.sqrt(soft / modes.mass_kg) / (2 * math.pi)
    assert modes.frequencies_Hz[0] < 1e-6 * expected
    assert modes.frequencies_Hz[1:3] == pytest.approx([expected, expected], rel=1e-4)


def test_modes_cli_json_and_png(tmp_path, capsys):
    argv = [
        "modes",
        str(CASES / "demo.toml"),
        "--body",
        "gear",
        "--count",
        "3",
        "--json",
        "--mesh-dir",
        str(tmp_path / "m"),
        "--png",
        str(tmp_path / "png"),
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"body", "hub", "dofs", "frequencies_Hz", "mass_kg", "polar_inertia_kg_m2"} <= set(out)
    assert out["body"] == "gear" and out["hub"] == "free-rotation" and len(out["frequencies_Hz"]) == 3
    assert len(list((tmp_path / "png").glob("*.png"))) == 3


@pytest.mark.slow
def test_hcr_gear_flexible_frequencies_converge_under_refinement(hcr_case, hcr_pair):
    """First five flexible in-plane frequencies: default mesh vs flank and body sizes halved."""
    default = body_modes(hcr_case, "gear", count=6, mesh=build_body_mesh(hcr_case, hcr_pair, "gear", 2))
    fine_mesh_spec = dataclasses.replace(
        hcr_case.mesh,
        flank_element_size=hcr_case.mesh.flank_element_size / 2,
        body_element_size=hcr_case.mesh.body_element_size / 2,
    )
    fine_case = dataclasses.replace(hcr_case, mesh=fine_mesh_spec)
    fine = body_modes(fine_case, "gear", count=6, mesh=build_body_mesh(fine_case, hcr_pair, "gear", 2))
    change = np.abs(default.frequencies_Hz[1:] / fine.frequencies_Hz[1:] - 1)
    print("default", default.frequencies_Hz[1:], "fine", fine.frequencies_Hz[1:], "change", change)
    assert change.max() < 0.01
