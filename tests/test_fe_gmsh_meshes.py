"""FE on unstructured gmsh meshes read through meshio (VTK node order): tet10 ordering,
patch tests, and the free thin ring's in-plane frequencies."""

import gmsh
import meshio
import numpy as np
import pytest
import scipy.sparse.linalg as spla

from nlrom.fe.assembly import assemble_stiffness_and_mass, mesh_coordinates
from nlrom.fe.elements import get_element_type, jacobians, kernel_arguments
from nlrom.fe.material import IsotropicMaterial
from nlrom.fe.modal import modal_analysis
from nlrom.fe.rigid_body import rigid_body_modes

STEEL = IsotropicMaterial(youngs_modulus=210e9, poisson_ratio=0.3, density=7850.0)
GMSH_TET10_TO_VTK = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 8])


def gmsh_quadratic_mesh(build_geometry, element_type, mesh_size, path):
    """Mesh the OCC geometry made by ``build_geometry()`` at second order, write ``path`` (.msh)
    and read it back through meshio. Returns (nodes, elements, raw gmsh element coordinates)."""
    element_type = get_element_type(element_type)
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        build_geometry()
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", mesh_size)
        gmsh.model.mesh.generate(element_type.dimension)
        gmsh.model.mesh.setOrder(2)
        tags, coordinates, _ = gmsh.model.mesh.getNodes()
        gmsh_type = {"tri6": 9, "tet10": 11}[element_type.name]
        _, element_node_tags = gmsh.model.mesh.getElementsByType(gmsh_type)
        node_position = {tag: k for k, tag in enumerate(tags)}
        raw = coordinates.reshape(-1, 3)[[node_position[t] for t in element_node_tags]]
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    mesh = meshio.read(path)
    elements = mesh.cells_dict[element_type.meshio_name]
    used, compact = np.unique(elements, return_inverse=True)
    nodes = mesh_coordinates(mesh.points[used] if element_type.dimension == 3 else mesh.points[used, :2], element_type)
    return nodes, compact.reshape(elements.shape), raw.reshape(len(elements), -1, 3)


def unit_square():
    gmsh.model.occ.addRectangle(0.0, 0.0, 0.0, 1.0, 1.0)


def unit_cube():
    gmsh.model.occ.addBox(0.0, 0.0, 0.0, 1.0, 1.0, 1.0)


@pytest.fixture(scope="module")
def square_mesh(tmp_path_factory):
    return gmsh_quadratic_mesh(unit_square, "tri6", 0.3, tmp_path_factory.mktemp("m") / "s.msh")


@pytest.fixture(scope="module")
def cube_mesh(tmp_path_factory):
    return gmsh_quadratic_mesh(unit_cube, "tet10", 0.45, tmp_path_factory.mktemp("m") / "c.msh")


def test_meshio_tet10_is_vtk_order_and_gmsh_order_swaps_last_two(cube_mesh):
    """Straight-sided tets: node 4 + k must be the midpoint of VTK edge k."""
    nodes, elements, raw_gmsh = cube_mesh
    tet10 = get_element_type("tet10")
    first, second = np.array(tet10.edges).T
    element_nodes = nodes[elements]
    midpoints = (element_nodes[:, first] + element_nodes[:, second]) / 2.0
    np.testing.assert_allclose(element_nodes[:, 4:], midpoints, atol=1e-12)
    np.testing.assert_allclose(raw_gmsh[:, GMSH_TET10_TO_VTK], element_nodes, atol=1e-12)
    assert not np.allclose(raw_gmsh[:, 8:], element_nodes[:, 8:])


@pytest.mark.parametrize("mesh_name", ["square_mesh", "cube_mesh"])
def test_patch_test_linear_field_gives_constant_strain(mesh_name, request):
    """Impose u = A x + b on the boundary of an irregular mesh; the interior solution must be
    the same linear field and the displacement gradient A at every quadrature point."""
    nodes, elements, _ = request.getfixturevalue(mesh_name)
    dimension = nodes.shape[1]
    element_type = get_element_type("tri6" if dimension == 2 else "tet10")
    thickness = 0.01 if dimension == 2 else None
    stiffness, _ = assemble_stiffness_and_mass(nodes, elements, element_type, STEEL, thickness)
    rng = np.random.default_rng(1)
    gradient = 1e-3 * rng.standard_normal((dimension, dimension))
    exact = (nodes @ gradient.T + 1e-3 * rng.standard_normal(dimension)).ravel()

    on_boundary = np.any(np.isclose(nodes, 0.0) | np.isclose(nodes, 1.0), axis=1)
    held = (np.flatnonzero(on_boundary)[:, None] * dimension + np.arange(dimension)).ravel()
    interior = np.setdiff1d(np.arange(nodes.size), held)
    assert len(interior) > 0
    displacement = exact.copy()
    displacement[interior] = spla.spsolve(
        stiffness[interior][:, interior].tocsc(), -stiffness[interior][:, held] @ exact[held]
    )
    np.testing.assert_allclose(displacement, exact, rtol=0, atol=1e-11)

    _, shape_gradients = kernel_arguments(element_type, element_type.stiffness_rule)
    element_coordinates = nodes[elements]
    physical_gradients = np.einsum(
        "qak,eqkj->eqaj", shape_gradients, np.linalg.inv(jacobians(element_coordinates, shape_gradients))
    )
    element_displacement = displacement.reshape(-1, dimension)[elements]
    displacement_gradient = np.einsum("eai,eqaj->eqij", element_displacement, physical_gradients)
    np.testing.assert_allclose(
        displacement_gradient, np.broadcast_to(gradient, displacement_gradient.shape), rtol=0, atol=1e-11
    )

    rigid = rigid_body_modes(nodes, nodes.mean(axis=0)).reshape(nodes.size, -1)
    assert np.abs(stiffness @ rigid).max() < 1e-12 * np.abs(stiffness).max()


def test_free_thin_ring_in_plane_frequencies(tmp_path):
    """Free thin ring, R/h = 40, plane stress: f_n = n (n^2 - 1) / (2 pi R^2 sqrt(n^2 + 1))
    sqrt(E I / (rho A)), n = 2..5 (Blevins table 4.16), within 1%; each n is a double mode,
    after the 3 rigid modes of the free body."""
    mean_radius, depth, face_width = 0.2, 0.005, 0.01
    inner, outer = mean_radius - depth / 2, mean_radius + depth / 2

    def annulus():
        gmsh.model.occ.cut(
            [(2, gmsh.model.occ.addDisk(0, 0, 0, outer, outer))], [(2, gmsh.model.occ.addDisk(0, 0, 0, inner, inner))]
        )

    nodes, elements, _ = gmsh_quadratic_mesh(annulus, "tri6", depth / 2, tmp_path / "ring.msh")
    radius = np.hypot(*nodes.T)
    assert radius.min() == pytest.approx(inner, rel=1e-9)
    assert radius.max() == pytest.approx(outer, rel=1e-9)
    stiffness, mass = assemble_stiffness_and_mass(nodes, elements, "tri6", STEEL, face_width)
    result = modal_analysis(stiffness, mass, mode_count=11)

    circumferential_order = np.arange(2, 6)
    second_moment, area = face_width * depth**3 / 12.0, face_width * depth
    theory = (
        circumferential_order
        * (circumferential_order**2 - 1)
        / (2 * np.pi * mean_radius**2 * np.sqrt(circumferential_order**2 + 1))
        * np.sqrt(STEEL.youngs_modulus * second_moment / (STEEL.density * area))
    )
    assert np.all(result.frequencies_hz[:3] < 1e-4 * theory[0])
    pairs = result.frequencies_hz[3:].reshape(4, 2)
    np.testing.assert_allclose(pairs, np.column_stack([theory, theory]), rtol=0.01)
    np.testing.assert_allclose(pairs[:, 0], pairs[:, 1], rtol=1e-4)
