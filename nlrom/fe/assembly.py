"""Vectorised sparse assembly of global stiffness and consistent mass matrices.

Global DoF numbering: dof = node * dim + component (u, v[, w] interleaved per node).
"""

import numpy as np
import scipy.sparse as sp

from nlrom.fe.elements import (
    element_mass_matrices,
    element_stiffness_matrices,
    get_element_type,
    jacobians,
    kernel_arguments,
)
from nlrom.fe.material import elasticity_matrix, plane_strain_elasticity, validate_material


def element_dofs(elements: np.ndarray, dimension: int) -> np.ndarray:
    """Global DoFs of each element, (n_elements, node_count * dim): node * dim + component."""
    return (elements[:, :, None] * dimension + np.arange(dimension)).reshape(len(elements), -1)


def assemble_matrix(element_matrices: np.ndarray, dofs: np.ndarray, dof_count: int) -> sp.csr_matrix:
    """Sum element matrices (n_elements, n, n) into a CSR matrix of size ``dof_count``:
    A[dofs[e, m], dofs[e, n]] += A_e[m, n]."""
    per_element = dofs.shape[1]
    rows = np.repeat(dofs, per_element, axis=1).ravel()
    columns = np.tile(dofs, (1, per_element)).ravel()
    matrix = sp.coo_matrix((element_matrices.ravel(), (rows, columns)), shape=(dof_count, dof_count)).tocsr()
    matrix.sum_duplicates()
    return matrix


def mesh_coordinates(nodes, element_type) -> np.ndarray:
    """Node coordinates with as many columns as the element's dimension.

    A 2D mesh may come with a z column (meshio does this); it must be zero and is dropped.
    """
    element_type = get_element_type(element_type)
    nodes = np.asarray(nodes, dtype=float)
    dimension = element_type.dimension
    if nodes.ndim != 2 or nodes.shape[1] not in (2, 3) or nodes.shape[1] < dimension:
        raise ValueError(f"nodes must have shape (n_nodes, {dimension}) for {element_type.name}, got {nodes.shape}")
    if nodes.shape[1] > dimension:
        if np.any(nodes[:, 2] != 0.0):
            raise ValueError("2D mesh nodes have a non-zero z coordinate; a plane-stress mesh must lie in z = 0")
        nodes = nodes[:, :dimension]
    if not np.all(np.isfinite(nodes)):
        raise ValueError("nodes contain non-finite coordinates")
    return np.ascontiguousarray(nodes)


def validate_mesh(nodes, elements, element_type) -> tuple:
    """Check a mesh and return (coordinates (n_nodes, dim), elements int64, ElementType).

    Raises ValueError for: wrong shapes, indices outside the node range, nodes used by no
    element (they would make K and M singular), or a Jacobian determinant <= 0 at a quadrature
    point (inverted or clockwise-oriented element).
    """
    element_type = get_element_type(element_type)
    coordinates = mesh_coordinates(nodes, element_type)
    elements = np.asarray(elements)
    if elements.ndim != 2 or elements.shape[1] != element_type.node_count:
        raise ValueError(
            f"elements must have shape (n_elements, {element_type.node_count}) "
            f"for {element_type.name}, got {elements.shape}"
        )
    if not np.issubdtype(elements.dtype, np.integer):
        raise ValueError(f"elements must hold integer node indices, got {elements.dtype}")
    elements = elements.astype(np.int64)
    if len(elements) == 0:
        raise ValueError("mesh has no elements")
    if elements.min() < 0 or elements.max() >= len(coordinates):
        raise ValueError(
            f"element node indices must lie in [0, {len(coordinates) - 1}], got [{elements.min()}, {elements.max()}]"
        )
    unused = np.setdiff1d(np.arange(len(coordinates)), elements)
    if len(unused):
        raise ValueError(
            f"{len(unused)} nodes are used by no element (first: {unused[:5]}); remove them before assembly"
        )
    for rule in (element_type.stiffness_rule, element_type.mass_rule):
        _, gradients = kernel_arguments(element_type, rule)
        determinant = np.linalg.det(jacobians(coordinates[elements], gradients))
        bad = np.flatnonzero(determinant.min(axis=1) <= 0.0)
        if len(bad):
            raise ValueError(
                f"{len(bad)} {element_type.name} elements have a Jacobian "
                f"determinant <= 0 (inverted or clockwise; first: {bad[:5]})"
            )
    return coordinates, elements, element_type


def element_thickness(thickness, element_count: int, dimension: int) -> np.ndarray:
    """Thickness per element: required (scalar or (n_elements,), > 0) in 2D, ones in 3D."""
    if dimension == 3:
        if thickness is not None:
            raise ValueError("thickness applies to 2D plane-stress elements only")
        return np.ones(element_count)
    if thickness is None:
        raise ValueError("thickness is required for 2D plane-stress elements")
    thickness = np.broadcast_to(np.asarray(thickness, dtype=float), (element_count,)).copy()
    if not np.all(np.isfinite(thickness)) or np.any(thickness <= 0.0):
        raise ValueError("thickness must be finite and > 0 m for every element")
    return thickness


def assemble_stiffness_and_mass(nodes, elements, element_type, material, thickness=None, strain_fraction=None) -> tuple:
    """Global stiffness K and consistent mass M of a linear elastic mesh (CSR, SI units).

    Parameters
    ----------
    nodes : (n_nodes, 2 or 3) coordinates [m]; a 2D mesh may carry a zero z column.
    elements : (n_elements, node_count) node indices, VTK ordering.
    element_type : 'tri6' (plane stress) or 'tet10'.
    material : object with youngs_modulus [Pa], poisson_ratio, density [kg/m3].
    thickness : scalar or (n_elements,) plane-stress thickness [m]; 2D only.
    strain_fraction : scalar or (n_elements,) psi in [0, 1], 2D only: each element's D is
        (1 - psi) D_plane_stress + psi D_plane_strain (generalised plane model,
        :mod:`nlrom.fe.plane_model`); None or 0 is plane stress. K is linear in D, so the
        blend is done on the element matrices.

    Returns
    -------
    (K, M) : scipy.sparse.csr_matrix, both (n_nodes dim, n_nodes dim), DoF node * dim + c.
    """
    validate_material(material)
    coordinates, elements, element_type = validate_mesh(nodes, elements, element_type)
    dimension = element_type.dimension
    thickness = element_thickness(thickness, len(elements), dimension)
    element_coordinates = coordinates[elements]
    dofs = element_dofs(elements, dimension)
    dof_count = coordinates.size
    element_stiffness = element_stiffness_matrices(
        element_coordinates, element_type, elasticity_matrix(material, dimension), thickness
    )
    if strain_fraction is not None:
        if dimension != 2:
            raise ValueError("strain_fraction applies to 2D elements only")
        psi = np.broadcast_to(np.asarray(strain_fraction, dtype=float), (len(elements),))
        if not np.all((psi >= 0.0) & (psi <= 1.0)):
            raise ValueError("strain_fraction must lie in [0, 1] for every element")
        blended = np.flatnonzero(psi > 0.0)
        if len(blended):
            strain = element_stiffness_matrices(
                element_coordinates[blended],
                element_type,
                plane_strain_elasticity(material.youngs_modulus, material.poisson_ratio),
                thickness[blended],
            )
            weight = psi[blended, None, None]
            element_stiffness[blended] = (1.0 - weight) * element_stiffness[blended] + weight * strain
    stiffness = assemble_matrix(element_stiffness, dofs, dof_count)
    mass = assemble_matrix(
        element_mass_matrices(element_coordinates, element_type, material.density * thickness), dofs, dof_count
    )
    return stiffness, mass
