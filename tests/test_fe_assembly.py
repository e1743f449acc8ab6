"""Global assembly: symmetry, mass, input checks, and the Timoshenko cantilever."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from nlrom.fe.assembly import assemble_stiffness_and_mass, element_dofs
from nlrom.fe.elements import get_element_type
from nlrom.fe.material import IsotropicMaterial
from nlrom.fe.structured_mesh import box_mesh, orient_positively

STEEL = IsotropicMaterial(youngs_modulus=210e9, poisson_ratio=0.3, density=7850.0)
UNIT_MATERIAL = IsotropicMaterial(youngs_modulus=1.0, poisson_ratio=0.3, density=1.0)
# VTK tet10 faces as tri6 (corners a, b, c, then mid-edges ab, bc, ca)
TET10_FACES = ((0, 1, 2, 4, 5, 6), (0, 1, 3, 4, 8, 7), (1, 2, 3, 5, 9, 8), (0, 2, 3, 6, 9, 7))


def perturbed_box_mesh(lengths, divisions, element_type, seed=0):
    """Structured box mesh with interior corner nodes moved randomly (straight edges kept:
    mid-edge nodes are put back at their edge midpoints), so the volume is the box's."""
    nodes, elements = box_mesh(lengths, divisions, element_type)
    dimension = nodes.shape[1]
    lengths = np.asarray(lengths, float)
    spacing = lengths / np.asarray(divisions)
    corner_nodes = np.unique(elements[:, : dimension + 1])
    interior = corner_nodes[np.all((nodes[corner_nodes] > 1e-12) & (nodes[corner_nodes] < lengths - 1e-12), axis=1)]
    rng = np.random.default_rng(seed)
    nodes = nodes.copy()
    nodes[interior] += 0.2 * spacing * rng.uniform(-1, 1, (len(interior), dimension))
    first, second = np.array(get_element_type(element_type).edges).T
    mids = elements[:, dimension + 1 :]
    nodes[mids] = (nodes[elements[:, first]] + nodes[elements[:, second]]) / 2.0
    return nodes, elements


@pytest.mark.parametrize(
    "element_type, lengths, divisions, thickness",
    [("tri6", (0.3, 0.2), (5, 4), 0.012), ("tet10", (0.3, 0.2, 0.1), (3, 2, 2), None)],
)
def test_assembled_matrices_are_symmetric_and_mass_is_rho_volume(element_type, lengths, divisions, thickness):
    nodes, elements = perturbed_box_mesh(lengths, divisions, element_type)
    stiffness, mass = assemble_stiffness_and_mass(nodes, elements, element_type, STEEL, thickness)
    for matrix in (stiffness, mass):
        assert abs(matrix - matrix.T).max() <= 1e-14 * abs(matrix).max()
    volume = np.prod(lengths) * (thickness or 1.0)
    dimension = len(lengths)
    for component in range(dimension):
        assert mass[component::dimension, component::dimension].sum() == pytest.approx(
            STEEL.density * volume, rel=1e-13
        )
    # no mass couples different components
    assert abs(mass[0::dimension, 1::dimension]).max() == 0.0


def test_element_dofs_are_node_times_dim_plus_component():
    np.testing.assert_array_equal(element_dofs(np.array([[4, 0, 7]]), 3), [[12, 13, 14, 0, 1, 2, 21, 22, 23]])


def test_assembly_refuses_bad_input():
    nodes, elements = box_mesh((1.0, 1.0), (1, 1), "tri6")
    with pytest.raises(ValueError, match="thickness is required"):
        assemble_stiffness_and_mass(nodes, elements, "tri6", STEEL)
    with pytest.raises(ValueError, match="thickness must be"):
        assemble_stiffness_and_mass(nodes, elements, "tri6", STEEL, -0.01)
    with pytest.raises(ValueError, match="poisson_ratio"):
        IsotropicMaterial(210e9, 0.5, 7850.0)
    flipped = elements[:, [0, 2, 1, 5, 4, 3]]
    with pytest.raises(ValueError, match="Jacobian determinant <= 0"):
        assemble_stiffness_and_mass(nodes, flipped, "tri6", STEEL, 0.01)
    with pytest.raises(ValueError, match="used by no element"):
        assemble_stiffness_and_mass(np.vstack([nodes, [5.0, 5.0]]), elements, "tri6", STEEL, 0.01)
    with pytest.raises(ValueError, match="node indices must lie"):
        assemble_stiffness_and_mass(nodes, elements + 1, "tri6", STEEL, 0.01)
    with pytest.raises(ValueError, match="shape"):
        assemble_stiffness_and_mass(nodes, elements[:, :3], "tri6", STEEL, 0.01)


def tip_load_weights_2d(tip_nodes, depth, divisions):
    """Consistent nodal weights int N_a dy / depth of a uniform traction on the quadratic tip
    edges (Simpson: 1/6, 2/3, 1/6 of each edge), tip nodes sorted by y."""
    segment = depth / divisions
    weights = np.zeros(len(tip_nodes))
    weights[0:-1:2] += segment / 6
    weights[2::2] += segment / 6
    weights[1::2] += 2 * segment / 3
    return weights / depth


def tip_load_weights_3d(nodes, elements, length, section_area):
    """Consistent nodal weights int N_a dA / A of a uniform traction on the tip face x = L,
    from the tri6 mass matrix of the tip face (rho t = 1): int N_a = sum_b int N_a N_b."""
    faces = np.concatenate([elements[:, list(face)] for face in TET10_FACES])
    tip_faces = faces[np.all(np.isclose(nodes[faces, 0], length), axis=1)]
    tip_nodes, face_elements = np.unique(tip_faces, return_inverse=True)
    face_nodes = nodes[tip_nodes][:, 1:]
    face_elements = orient_positively(face_nodes, face_elements.reshape(tip_faces.shape), "tri6")
    _, face_mass = assemble_stiffness_and_mass(face_nodes, face_elements, "tri6", UNIT_MATERIAL, 1.0)
    return tip_nodes, np.asarray(face_mass[0::2, 0::2].sum(axis=1)).ravel() / section_area


@pytest.mark.parametrize("element_type", ["tri6", "tet10"])
def test_cantilever_tip_deflection_matches_timoshenko(element_type):
    """Tip load P, delta = P L^3 / (3 E I) + P L / (kappa G A) within 1%.

    Root: every node of the section x = 0 fully clamped. This also stops the Poisson
    contraction there, a local stiffening over about one depth h that beam theory does not
    have; the beams are slender (2D: L/h = 10, kappa = 5/6; 3D square section: L/h = 20,
    Cowper kappa = 10 (1 + nu) / (12 + 11 nu)) so the effect stays a few 0.1%.
    Tip: uniform shear traction, consistent nodal loads; delta = f^T u / P is the
    work-conjugate (load-weighted mean) tip deflection.
    """
    length, load = 1.0, 1000.0
    nu, youngs, shear = STEEL.poisson_ratio, STEEL.youngs_modulus, STEEL.shear_modulus
    if element_type == "tri6":
        depth, thickness, divisions = 0.1, 0.01, (40, 4)
        nodes, elements = box_mesh((length, depth), divisions, "tri6")
        tip = np.flatnonzero(np.isclose(nodes[:, 0], length))
        tip = tip[np.argsort(nodes[tip, 1])]
        weights = tip_load_weights_2d(tip, depth, divisions[1])
        area, second_moment, kappa = thickness * depth, thickness * depth**3 / 12, 5 / 6
    else:
        depth, thickness, divisions = 0.05, None, (40, 2, 2)
        nodes, elements = box_mesh((length, depth, depth), divisions, "tet10")
        area, second_moment = depth**2, depth**4 / 12
        kappa = 10 * (1 + nu) / (12 + 11 * nu)
        tip, weights = tip_load_weights_3d(nodes, elements, length, area)
    assert weights.sum() == pytest.approx(1.0, rel=1e-13)
    dimension = nodes.shape[1]
    stiffness, _ = assemble_stiffness_and_mass(nodes, elements, element_type, STEEL, thickness)
    force = np.zeros(nodes.size)
    force[tip * dimension + 1] = load * weights
    root = np.flatnonzero(nodes[:, 0] == 0.0)
    held = (root[:, None] * dimension + np.arange(dimension)).ravel()
    free = np.setdiff1d(np.arange(nodes.size), held)
    displacement = np.zeros(nodes.size)
    displacement[free] = spla.spsolve(stiffness[free][:, free].tocsc(), force[free])

    deflection = force @ displacement / load
    timoshenko = load * length**3 / (3 * youngs * second_moment) + load * length / (kappa * shear * area)
    assert deflection == pytest.approx(timoshenko, rel=0.01)
