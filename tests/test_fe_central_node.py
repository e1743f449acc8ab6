"""Rigid link of the bore to a central node: exact kinematics and boundary conditions."""

import numpy as np
import pytest

from nlrom.fe.assembly import assemble_stiffness_and_mass
from nlrom.fe.central_node import reduce_to_central_node, rigid_link_transformation
from nlrom.fe.material import IsotropicMaterial
from nlrom.fe.modal import modal_analysis, modal_assurance_criterion, total_mass
from nlrom.fe.rigid_body import rigid_body_modes
from nlrom.fe.structured_mesh import annulus_mesh, box_mesh

STEEL = IsotropicMaterial(youngs_modulus=210e9, poisson_ratio=0.3, density=7850.0)
INNER_RADIUS, OUTER_RADIUS, FACE_WIDTH = 0.02, 0.06, 0.01


@pytest.fixture(scope="module")
def disk():
    """Annular disk (tri6), bore = nodes on the inner circle; (nodes, K, M, bore)."""
    nodes, elements = annulus_mesh(INNER_RADIUS, OUTER_RADIUS, 4, 48)
    stiffness, mass = assemble_stiffness_and_mass(nodes, elements, "tri6", STEEL, FACE_WIDTH)
    bore = np.flatnonzero(np.isclose(np.hypot(*nodes.T), INNER_RADIUS))
    return nodes, stiffness, mass, bore


@pytest.fixture(scope="module")
def block():
    """tet10 block with a 'bore' made of the nodes of its face x = 0; (nodes, K, M, bore)."""
    nodes, elements = box_mesh((0.04, 0.03, 0.02), (2, 2, 1), "tet10")
    stiffness, mass = assemble_stiffness_and_mass(nodes, elements, "tet10", STEEL)
    return nodes, stiffness, mass, np.flatnonzero(nodes[:, 0] == 0.0)


def test_central_dofs_move_bore_nodes_as_a_rigid_body_2d(disk):
    """u_i = u_c - theta y_i, v_i = v_c + theta x_i at the bore; free nodes untouched."""
    nodes, _, _, bore = disk
    centre = np.array([0.001, -0.002])
    transformation, free_nodes = rigid_link_transformation(nodes, bore, centre)
    central = np.zeros(transformation.shape[1])
    central[-3:] = [1e-5, -2e-5, 3e-4]  # u_c, v_c, theta_z
    displacement = (transformation @ central).reshape(-1, 2)
    arm = nodes[bore] - centre
    np.testing.assert_allclose(displacement[bore, 0], 1e-5 - 3e-4 * arm[:, 1], rtol=1e-15)
    np.testing.assert_allclose(displacement[bore, 1], -2e-5 + 3e-4 * arm[:, 0], rtol=1e-15)
    assert not displacement[free_nodes].any()


def test_central_dofs_move_bore_nodes_as_a_rigid_body_3d(block):
    """u_i = u_c + theta x (x_i - x_c) for all six central DoFs."""
    nodes, _, _, bore = block
    centre = np.array([0.0, 0.015, 0.01])
    transformation, free_nodes = rigid_link_transformation(nodes, bore, centre)
    central_motion = np.array([1e-5, 2e-5, -3e-5, 1e-4, -2e-4, 3e-4])
    reduced = np.zeros(transformation.shape[1])
    reduced[-6:] = central_motion
    displacement = (transformation @ reduced).reshape(-1, 3)
    expected = central_motion[:3] + np.cross(central_motion[3:], nodes[bore] - centre)
    np.testing.assert_allclose(displacement[bore], expected, rtol=1e-14, atol=1e-20)
    assert not displacement[free_nodes].any()


@pytest.mark.parametrize("body", ["disk", "block"])
def test_rigid_motion_of_linked_body_has_zero_strain_energy(body, request):
    """q = (rigid field on free nodes, the same motion at the central node): T q is the
    rigid field on every node and q^T K_r q = 0 to round-off (no penalty stiffness)."""
    nodes, stiffness, mass, bore = request.getfixturevalue(body)
    centre = nodes[bore].mean(axis=0)
    transformation, free_nodes = rigid_link_transformation(nodes, bore, centre)
    reduced_stiffness = transformation.T @ stiffness @ transformation
    rigid = rigid_body_modes(nodes, centre)
    for mode in range(rigid.shape[2]):
        reduced = np.concatenate([rigid[free_nodes, :, mode].ravel(), np.eye(rigid.shape[2])[mode]])
        np.testing.assert_allclose(transformation @ reduced, rigid[:, :, mode].ravel(), atol=1e-15)
        energy_scale = abs(reduced_stiffness).max() * (reduced @ reduced)
        assert abs(reduced @ (reduced_stiffness @ reduced)) < 1e-13 * energy_scale


def rigid_rotation_reduced(model, nodes):
    """Reduced vector of a unit rigid rotation about z through the centre."""
    rotation = rigid_body_modes(nodes, model.centre)[:, :, -1]
    reduced = np.zeros(model.stiffness.shape[0])
    reduced[: len(model.free_nodes) * model.dimension] = rotation[model.free_nodes].ravel()
    reduced[model.central_dofs["theta_z"]] = 1.0
    return reduced


@pytest.mark.parametrize("body", ["disk", "block"])
def test_free_rotation_leaves_one_rigid_mode_the_rotation(body, request):
    nodes, stiffness, mass, bore = request.getfixturevalue(body)
    centre = nodes[bore].mean(axis=0)
    model = reduce_to_central_node(nodes, stiffness, mass, bore, centre, "free-rotation")
    assert model.central_dof_names == ("theta_z",)
    result = modal_analysis(model.stiffness, model.mass, mode_count=3)
    frequencies = result.frequencies_hz
    assert frequencies[0] < 1e-5 * frequencies[1]
    assert frequencies[1] > 100.0
    mac = modal_assurance_criterion(result.mode_shapes[:, 0], rigid_rotation_reduced(model, nodes))
    assert mac[0, 0] > 1.0 - 1e-9
    # mapped back to the mesh, the mode is a rigid rotation of every node
    nodal = result.nodal_mode_shapes(model.dimension, model.transformation)[0]
    assert modal_assurance_criterion(nodal.ravel(), rigid_body_modes(nodes, centre)[:, :, -1].ravel())[0, 0] > 1 - 1e-9
    np.testing.assert_array_equal(model.full_displacements(result.mode_shapes[:, 0]), nodal)


@pytest.mark.parametrize("body", ["disk", "block"])
def test_fixed_central_node_leaves_no_rigid_mode(body, request):
    nodes, stiffness, mass, bore = request.getfixturevalue(body)
    model = reduce_to_central_node(nodes, stiffness, mass, bore, nodes[bore].mean(axis=0), "fixed")
    assert model.central_dof_names == ()
    assert model.stiffness.shape[0] == (len(nodes) - len(bore)) * nodes.shape[1]
    result = modal_analysis(model.stiffness, model.mass, mode_count=2)
    assert result.frequencies_hz[0] > 100.0


def test_soft_bearing_gives_the_rigid_body_on_springs_frequency(disk):
    """Bearing springs k << body stiffness: translational modes at f = sqrt(k / m) / (2 pi),
    m the total mass of the disk, plus the free rotation at 0 Hz."""
    nodes, stiffness, mass, bore = disk
    bearing = np.array([1e4, 4e4])
    model = reduce_to_central_node(nodes, stiffness, mass, bore, np.zeros(2), "bearing", bearing_stiffness=bearing)
    assert model.central_dof_names == ("u", "v", "theta_z")
    result = modal_analysis(model.stiffness, model.mass, mode_count=4)
    disk_mass = total_mass(mass, nodes)
    assert result.frequencies_hz[0] < 1e-3
    np.testing.assert_allclose(result.frequencies_hz[1:3], np.sqrt(bearing / disk_mass) / (2 * np.pi), rtol=1e-5)
    assert result.frequencies_hz[3] > 100 * result.frequencies_hz[2]


def test_boundary_condition_input_is_checked(disk):
    nodes, stiffness, mass, bore = disk
    with pytest.raises(ValueError, match="boundary_condition must be one of"):
        reduce_to_central_node(nodes, stiffness, mass, bore, np.zeros(2), "pinned")
    with pytest.raises(ValueError, match="needs bearing_stiffness"):
        reduce_to_central_node(nodes, stiffness, mass, bore, np.zeros(2), "bearing")
    with pytest.raises(ValueError, match="bearing_stiffness must be 2"):
        reduce_to_central_node(nodes, stiffness, mass, bore, np.zeros(2), "bearing", bearing_stiffness=[1e8, -1.0])
    with pytest.raises(ValueError, match="repeated"):
        rigid_link_transformation(nodes, np.concatenate([bore, bore[:1]]), np.zeros(2))
