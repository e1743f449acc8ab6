"""Element level: quadrature exactness, shape functions, numba kernels against their python twins and
an independent einsum evaluation."""

import itertools
import math

import numpy as np
import pytest

from nlrom.fe.elements import (
    TET10,
    TETRAHEDRON_DEGREE_2,
    TETRAHEDRON_DEGREE_5,
    TRI6,
    TRIANGLE_DEGREE_2,
    TRIANGLE_DEGREE_5,
    element_mass_matrices,
    element_stiffness_matrices,
    get_element_type,
    kernel_arguments,
    mass_einsum,
    stiffness_einsum,
)
from nlrom.fe.material import elasticity_matrix, IsotropicMaterial
from nlrom.fe.rigid_body import rigid_body_modes

STEEL = IsotropicMaterial(youngs_modulus=210e9, poisson_ratio=0.3, density=7850.0)


def distorted_elements(element_type, count, seed=0):
    """Curved, distorted elements: every node (mid-edge nodes too) moved off its place."""
    rng = np.random.default_rng(seed)
    reference = element_type.reference_nodes
    stretch = np.eye(element_type.dimension) + 0.2 * rng.standard_normal(
        (count, element_type.dimension, element_type.dimension)
    )
    return np.einsum("eij,aj->eai", stretch, reference) + 0.04 * rng.standard_normal(
        (count, element_type.node_count, element_type.dimension)
    )


@pytest.mark.parametrize("rule", [TRIANGLE_DEGREE_2, TRIANGLE_DEGREE_5, TETRAHEDRON_DEGREE_2, TETRAHEDRON_DEGREE_5])
def test_quadrature_integrates_monomials_to_its_degree(rule):
    """int_simplex prod xi_k^a_k = prod a_k! / (sum a_k + dim)! (Dirichlet integral)."""
    dimension = rule.points.shape[1]
    worst = 0.0
    for powers in itertools.product(range(rule.degree + 1), repeat=dimension):
        if sum(powers) > rule.degree:
            continue
        exact = math.prod(math.factorial(p) for p in powers) / math.factorial(sum(powers) + dimension)
        numeric = rule.weights @ np.prod(rule.points ** np.array(powers), axis=1)
        worst = max(worst, abs(numeric / exact - 1.0))
    assert worst < 1e-14
    assert np.all(rule.weights > 0)


@pytest.mark.parametrize("element_type", [TRI6, TET10])
def test_shape_functions_are_nodal_and_complete(element_type):
    """N_a(x_b) = delta_ab; sum N_a = 1; sum N_a x_a = x (linear completeness); gradients
    agree with central differences."""
    np.testing.assert_allclose(
        element_type.shape_functions(element_type.reference_nodes), np.eye(element_type.node_count), atol=1e-15
    )
    points = TETRAHEDRON_DEGREE_5.points if element_type is TET10 else TRIANGLE_DEGREE_5.points
    values = element_type.shape_functions(points)
    np.testing.assert_allclose(values.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(values @ element_type.reference_nodes, points, atol=1e-14)
    step = 1e-6
    gradients = element_type.shape_gradients(points)
    for k in range(element_type.dimension):
        offset = step * np.eye(element_type.dimension)[k]
        central = (element_type.shape_functions(points + offset) - element_type.shape_functions(points - offset)) / (
            2 * step
        )
        np.testing.assert_allclose(gradients[:, :, k], central, atol=1e-8)


@pytest.mark.parametrize("element_type", [TRI6, TET10])
def test_kernels_match_their_python_twins_and_einsum_on_distorted_elements(element_type):
    """numba and python engines: the same loops, equal to round-off; both equal to the
    vectorised einsum evaluation (another algorithm: LAPACK inverse and determinant)."""
    element_coordinates = distorted_elements(element_type, count=20)
    thickness = np.linspace(0.005, 0.02, 20) if element_type is TRI6 else np.ones(20)
    elasticity = elasticity_matrix(STEEL, element_type.dimension)

    stiffness = [
        element_stiffness_matrices(element_coordinates, element_type, elasticity, thickness, engine=engine)
        for engine in ("numba", "python")
    ]
    _, gradients = kernel_arguments(element_type, element_type.stiffness_rule)
    reference = stiffness_einsum(
        element_coordinates,
        gradients,
        element_type.stiffness_rule.weights,
        elasticity,
        element_type.strain_operator,
        thickness,
    )
    assert np.abs(stiffness[0] - stiffness[1]).max() <= 1e-14 * np.abs(reference).max()
    assert np.abs(stiffness[0] - reference).max() <= 1e-12 * np.abs(reference).max()

    mass = [
        element_mass_matrices(element_coordinates, element_type, STEEL.density * thickness, engine=engine)
        for engine in ("numba", "python")
    ]
    values, gradients = kernel_arguments(element_type, element_type.mass_rule)
    reference = mass_einsum(
        element_coordinates, values, gradients, element_type.mass_rule.weights, STEEL.density * thickness
    )
    assert np.abs(mass[0] - mass[1]).max() <= 1e-14 * np.abs(reference).max()
    assert np.abs(mass[0] - reference).max() <= 1e-12 * np.abs(reference).max()


@pytest.mark.parametrize("element_type", [TRI6, TET10])
def test_element_stiffness_null_space_is_rigid_motion(element_type):
    """K_e r = 0 for the rigid motions (3 in 2D, 6 in 3D) and K_e has no other zero
    eigenvalue (full integration of a single element; no spurious modes)."""
    element_coordinates = distorted_elements(element_type, count=1, seed=3)
    elasticity = elasticity_matrix(STEEL, element_type.dimension)
    stiffness = element_stiffness_matrices(element_coordinates, element_type, elasticity, np.ones(1))[0]
    rigid = rigid_body_modes(element_coordinates[0], np.zeros(element_type.dimension))
    rigid = rigid.reshape(element_type.dof_count, -1)
    assert np.abs(stiffness @ rigid).max() < 1e-12 * np.abs(stiffness).max()
    eigenvalues = np.linalg.eigvalsh(stiffness)
    rigid_count = rigid.shape[1]
    assert np.all(eigenvalues[rigid_count:] > 1e-6 * eigenvalues[-1])


@pytest.mark.parametrize("element_type", [TRI6, TET10])
def test_element_mass_sums_to_density_times_volume(element_type):
    """sum_ab M[a dim, b dim] = rho V on straight-sided distorted elements, with the exact
    simplex volume V = det[x_1 - x_0, ..., x_dim - x_0] / dim!."""
    dimension = element_type.dimension
    corners = distorted_elements(element_type, count=10, seed=5)[:, : dimension + 1]
    first, second = np.array(element_type.edges).T
    element_coordinates = np.concatenate([corners, (corners[:, first] + corners[:, second]) / 2.0], axis=1)
    volume = np.linalg.det(corners[:, 1:] - corners[:, :1]) / math.factorial(dimension)
    assert np.all(volume > 0)
    mass = element_mass_matrices(element_coordinates, element_type, np.full(10, STEEL.density))
    for component in range(dimension):
        translational = mass[:, component::dimension, component::dimension].sum(axis=(1, 2))
        np.testing.assert_allclose(translational, STEEL.density * volume, rtol=1e-13)


def test_unknown_element_type_is_refused():
    with pytest.raises(ValueError, match="element_type must be one of"):
        get_element_type("quad8")
