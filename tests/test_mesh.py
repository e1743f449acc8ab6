"""Meshes: area/volume against the geometric profile, exact cyclic symmetry, groups, files."""

import math

import gmsh
import meshio
import numpy as np
import pytest

from nlrom.case import load_case
from nlrom.fe.elements import TET10, TETRAHEDRON_DEGREE_5, TRI6, TRIANGLE_DEGREE_5, jacobians
from nlrom.geometry import pair_geometry, tooth_profile
from nlrom.geometry.gear import profile_area
from nlrom.mesh import body_meshes, build_body_mesh
from nlrom.io.mesh import REGIONS

from conftest import CASES


def element_measures(body):
    """int det J per element (degree-5 rules: exact for curved quadratic tri6/tet10 det J up to 5)."""
    element, rule = (TRI6, TRIANGLE_DEGREE_5) if body.dim == 2 else (TET10, TETRAHEDRON_DEGREE_5)
    jac = jacobians(body.nodes[body.elements], element.shape_gradients(rule.points))
    return (np.linalg.det(jac) * rule.weights).sum(axis=1)


def geometric_measures(case, pair, name):
    """Profile area and volume from the rack-generated outline and the blank radii."""
    gear, spec = getattr(pair, name), case.gears()[name]
    r_rim, r_hub, r_bore = gear.root_radius - spec.rim_thickness, spec.hub_diameter / 2, spec.bore_diameter / 2
    toothed_rim = gear.teeth * profile_area(gear, tooth_profile(gear, 2000), r_rim)
    web, hub = math.pi * (r_rim**2 - r_hub**2), math.pi * (r_hub**2 - r_bore**2)
    area = toothed_rim + web + hub
    volume = toothed_rim * spec.face_width + web * spec.web_thickness + hub * spec.hub_width
    return area, volume


@pytest.fixture(scope="module")
def demo():
    case = load_case(CASES / "demo.toml")
    return case, pair_geometry(case)


@pytest.mark.parametrize("name", ["pinion", "gear"])
def test_2d_area_and_region_thickness_match_geometry(demo, name):
    case, pair = demo
    body = build_body_mesh(case, pair, name, 2)
    area, volume = geometric_measures(case, pair, name)
    measures = element_measures(body)
    assert measures.sum() == pytest.approx(area, rel=5e-3)
    assert (measures * body.element_thickness).sum() == pytest.approx(volume, rel=5e-3)
    assert abs(measures.sum() / area - 1) < 1e-4  # what it actually achieves


@pytest.mark.parametrize("case_file, name", [("demo.toml", "gear"), ("brake_helical.toml", "pinion")])
def test_3d_volume_matches_geometry(case_file, name):
    case = load_case(CASES / case_file)
    pair = pair_geometry(case)
    body = build_body_mesh(case, pair, name, 3)
    _, volume = geometric_measures(case, pair, name)
    measures = element_measures(body)
    assert np.all(measures > 0)
    assert measures.sum() == pytest.approx(volume, rel=5e-3)


@pytest.mark.parametrize("dim", [2, 3])
def test_one_tooth_permutation_maps_nodes_and_elements_onto_rotated_images(demo, dim):
    case, pair = demo
    body = build_body_mesh(case, pair, "pinion", dim)
    turn = 2 * math.pi / body.teeth
    c, s = math.cos(turn), math.sin(turn)
    rotated = body.nodes[:, :2] @ np.array([[c, s], [-s, c]])
    perm = body.tooth_permutation
    assert np.abs(body.nodes[perm, :2] - rotated).max() < 1e-9 * pair.pinion.tip_radius
    if dim == 3:
        assert np.array_equal(body.nodes[perm, 2], body.nodes[:, 2])
    # the permuted connectivity is the same set of elements
    as_set = {tuple(sorted(e)) for e in body.elements.tolist()}
    assert {tuple(sorted(e)) for e in perm[body.elements].tolist()} == as_set
    assert len(np.unique(perm)) == len(perm)
    assert np.array_equal(np.unique(body.elements), np.arange(len(body.nodes)))  # no unused node


def test_helical_3d_flank_nodes_follow_the_twisted_involute():
    case = load_case(CASES / "brake_helical.toml")
    pair = pair_geometry(case)
    gear = pair.pinion
    body = build_body_mesh(case, pair, "pinion", 3)
    nodes = body.nodes[body.node_groups["drive_flank"][3]]
    radius = np.hypot(nodes[:, 0], nodes[:, 1])
    inside = radius > gear.form_radius * (1 + 1e-6)
    angle = np.arctan2(nodes[:, 1], nodes[:, 0]) - 3 * gear.angular_pitch - gear.twist_angle(nodes[:, 2])
    error = np.abs(angle - gear.half_angle_at(radius)) * radius
    assert error[inside].max() < 1e-7  # metres (spline through the exact involute points)
    assert np.ptp(nodes[:, 2]) == pytest.approx(case.pinion.face_width)


def test_groups_name_every_tooths_flanks_fillet_and_bore(demo):
    case, pair = demo
    body = build_body_mesh(case, pair, "gear", 2)
    gear = pair.gear
    for group in ("drive_flank", "coast_flank", "root_fillet", "bore"):
        assert body.node_groups[group].shape[0] == gear.teeth
    for j in (0, 7):
        local = lambda ids: np.arctan2(*body.nodes[ids][:, ::-1].T) - j * gear.angular_pitch
        radius = lambda ids: np.hypot(*body.nodes[ids].T)
        drive, coast = body.node_groups["drive_flank"][j], body.node_groups["coast_flank"][j]
        assert np.all(local(drive) > 0) and np.all(local(coast) < 0)  # drive flank on the +theta side
        assert radius(drive).min() == pytest.approx(gear.form_radius, rel=1e-9)
        assert radius(drive).max() == pytest.approx(gear.tip_radius, rel=1e-9)
        error = np.abs(local(drive) - gear.half_angle_at(radius(drive))) * radius(drive)
        assert error.max() < 1e-7
        fillet = radius(body.node_groups["root_fillet"][j])
        assert fillet.min() == pytest.approx(gear.root_radius, rel=1e-9)
        assert fillet.max() == pytest.approx(gear.form_radius, rel=1e-9)
    bore = np.hypot(*body.nodes[body.node_groups["bore"].ravel()].T)
    assert np.allclose(bore, case.gear.bore_diameter / 2, rtol=1e-9)


def test_files_cache_and_physical_groups(tmp_path):
    case = load_case(CASES / "demo.toml")
    first = body_meshes(case, 2, tmp_path, ("msh", "vtu", "inp"))
    assert not any(r.cached for r in first.values())
    again = body_meshes(case, 2, tmp_path, ("msh", "vtu", "inp"))
    assert all(r.cached for r in again.values())
    assert np.array_equal(again["gear"].body.elements, first["gear"].body.elements)
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(tmp_path / "demo" / "gear_2d.msh"))
        names = {gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups()}
        node_count = len(gmsh.model.mesh.getNodes()[0])
        flank_nodes = gmsh.model.mesh.getNodesForPhysicalGroup(1, gmsh.model.getPhysicalGroups(1)[0][1])[0]
    finally:
        gmsh.finalize()
    assert {
        "hub",
        "web",
        "rim",
        "bore",
        "tooth000_drive_flank",
        "tooth029_coast_flank",
        "tooth015_root_fillet",
    } <= names
    assert node_count == len(first["gear"].body.nodes)
    assert len(flank_nodes) == first["gear"].body.node_groups["drive_flank"].shape[1]
    vtu = meshio.read(tmp_path / "demo" / "gear_2d.vtu")
    assert sum(len(c.data) for c in vtu.cells) == len(first["gear"].body.elements)
    assert not list((tmp_path / "demo").glob("*.partial"))
    regions = first["gear"].body.element_region
    assert set(np.unique(regions)) == set(REGIONS.values())
