"""Quadratic simplex elements (tri6 plane stress, tet10): quadrature, shape functions, kernels.

Node ordering is VTK's (what meshio hands over): corners first, then one node per edge in the
order of ``ElementType.edges``. Natural coordinates xi_k = L_k (k = 1..dim) are barycentric
coordinates, L_0 = 1 - sum_k xi_k. Element DoFs are interleaved per node: (u, v[, w]) node 0,
then node 1, ...

Each kernel (``stiffness_kernel``, ``mass_kernel``; :func:`nlrom.engine.kernel`) takes plain
arrays and writes into a preallocated output, element by element; ``engine="python"`` of
:func:`element_stiffness_matrices` and :func:`element_mass_matrices` runs its plain Python twin.
``stiffness_einsum`` and ``mass_einsum`` are a second, independent evaluation (einsum over all
elements at once, LAPACK inverse and determinant of the Jacobians), the reference the tests hold
both engines to.
"""

from dataclasses import dataclass
from itertools import permutations

import numpy as np

from nlrom.engine import kernel, select


@dataclass(frozen=True)
class QuadratureRule:
    """Points (n_points, dim) in natural coordinates and weights summing to the reference
    simplex volume (1/2 for the triangle, 1/6 for the tetrahedron); exact to ``degree``."""

    points: np.ndarray
    weights: np.ndarray
    degree: int


def _symmetric_rule(orbits, dimension, degree):
    """Rule from (barycentric generator, weight) pairs; each generator is expanded to all its
    distinct permutations, all sharing the weight."""
    points, weights = [], []
    for barycentric, weight in orbits:
        for permuted in sorted(set(permutations(barycentric))):
            points.append(permuted[1:])
            weights.append(weight)
    return QuadratureRule(np.array(points, dtype=float).reshape(-1, dimension), np.array(weights, dtype=float), degree)


_S15 = np.sqrt(15.0)
# Strang & Fix 3-point rule, degree 2 (Zienkiewicz & Taylor vol. 1, table 6.3).
TRIANGLE_DEGREE_2 = _symmetric_rule([((2 / 3, 1 / 6, 1 / 6), 1 / 6)], 2, 2)
# Radon 7-point rule, degree 5 (Zienkiewicz & Taylor vol. 1, table 6.3).
TRIANGLE_DEGREE_5 = _symmetric_rule(
    [
        ((1 / 3, 1 / 3, 1 / 3), 9 / 80),
        ((1 - 2 * (6 - _S15) / 21, (6 - _S15) / 21, (6 - _S15) / 21), (155 - _S15) / 2400),
        ((1 - 2 * (6 + _S15) / 21, (6 + _S15) / 21, (6 + _S15) / 21), (155 + _S15) / 2400),
    ],
    2,
    5,
)
_A4 = (5.0 - np.sqrt(5.0)) / 20.0
# 4-point rule, degree 2 (Zienkiewicz & Taylor vol. 1, table 6.4).
TETRAHEDRON_DEGREE_2 = _symmetric_rule([((1 - 3 * _A4, _A4, _A4, _A4), 1 / 24)], 3, 2)
# Walkington 14-point rule, degree 5, positive weights (Walkington 2000, "Quadrature on
# simplices of arbitrary dimension", CMU report; also Keast 1986 family).
_A14, _B14, _C14 = 0.0927352503108912, 0.3108859192633006, 0.4544962958743504
TETRAHEDRON_DEGREE_5 = _symmetric_rule(
    [
        ((1 - 3 * _A14, _A14, _A14, _A14), 0.01224884051939366),
        ((1 - 3 * _B14, _B14, _B14, _B14), 0.01878132095300264),
        ((_C14, _C14, 0.5 - _C14, 0.5 - _C14), 0.007091003462846911),
    ],
    3,
    5,
)


@dataclass(frozen=True)
class ElementType:
    """A quadratic simplex: corners 0..dim, then one node per corner pair in ``edges``.

    Shape functions (Zienkiewicz & Taylor vol. 1, sec. 8.8): corner N_i = L_i (2 L_i - 1),
    mid-edge N_ij = 4 L_i L_j.
    """

    name: str
    dimension: int
    edges: tuple
    stiffness_rule: QuadratureRule
    mass_rule: QuadratureRule
    vtk_cell_type: int
    meshio_name: str

    @property
    def node_count(self) -> int:
        return self.dimension + 1 + len(self.edges)

    @property
    def dof_count(self) -> int:
        return self.node_count * self.dimension

    @property
    def reference_nodes(self) -> np.ndarray:
        """Natural coordinates (node_count, dim) of the element nodes."""
        corners = np.vstack([np.zeros(self.dimension), np.eye(self.dimension)])
        mids = np.array([(corners[i] + corners[j]) / 2.0 for i, j in self.edges])
        return np.vstack([corners, mids])

    def _barycentric(self, points):
        points = np.atleast_2d(points)
        return np.hstack([1.0 - points.sum(axis=1, keepdims=True), points])

    def _barycentric_gradients(self):
        """dL_i / dxi_k, shape (dim + 1, dim)."""
        return np.vstack([-np.ones(self.dimension), np.eye(self.dimension)])

    def shape_functions(self, points) -> np.ndarray:
        """N_a at natural ``points`` (n_points, dim), shape (n_points, node_count)."""
        barycentric = self._barycentric(points)
        first, second = np.array(self.edges).T
        corners = barycentric * (2.0 * barycentric - 1.0)
        mids = 4.0 * barycentric[:, first] * barycentric[:, second]
        return np.hstack([corners, mids])

    def shape_gradients(self, points) -> np.ndarray:
        """dN_a / dxi_k at natural ``points``, shape (n_points, node_count, dim)."""
        barycentric = self._barycentric(points)
        gradients = self._barycentric_gradients()
        first, second = np.array(self.edges).T
        corners = (4.0 * barycentric - 1.0)[:, :, None] * gradients[None]
        mids = 4.0 * (
            barycentric[:, second, None] * gradients[None, first]
            + barycentric[:, first, None] * gradients[None, second]
        )
        return np.concatenate([corners, mids], axis=1)

    @property
    def strain_operator(self) -> np.ndarray:
        """P[s, i, j] with engineering strain eps_s = sum_ij P[s, i, j] du_i/dx_j.

        Voigt order 2D (exx, eyy, gxy); 3D (exx, eyy, ezz, gyz, gxz, gxy).
        """
        if self.dimension == 2:
            pairs = [(0, 0), (1, 1), (0, 1)]
        else:
            pairs = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
        operator = np.zeros((len(pairs), self.dimension, self.dimension))
        for component, (i, j) in enumerate(pairs):
            operator[component, i, j] = 1.0
            operator[component, j, i] = 1.0
        return operator


TRI6 = ElementType(
    "tri6", 2, ((0, 1), (1, 2), (2, 0)), TRIANGLE_DEGREE_2, TRIANGLE_DEGREE_5, vtk_cell_type=22, meshio_name="triangle6"
)
TET10 = ElementType(
    "tet10",
    3,
    ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)),
    TETRAHEDRON_DEGREE_2,
    TETRAHEDRON_DEGREE_5,
    vtk_cell_type=24,
    meshio_name="tetra10",
)
ELEMENT_TYPES = {element.name: element for element in (TRI6, TET10)}


def get_element_type(element_type) -> ElementType:
    """The ElementType for a name ('tri6', 'tet10') or an ElementType itself."""
    if isinstance(element_type, ElementType):
        return element_type
    if element_type not in ELEMENT_TYPES:
        raise ValueError(f"element_type must be one of {sorted(ELEMENT_TYPES)}, got {element_type!r}")
    return ELEMENT_TYPES[element_type]


@kernel
def _invert_jacobian(jacobian, inverse):
    """Write J^-1 into ``inverse`` (2x2 or 3x3) and return det J."""
    if jacobian.shape[0] == 2:
        determinant = jacobian[0, 0] * jacobian[1, 1] - jacobian[0, 1] * jacobian[1, 0]
        inverse[0, 0] = jacobian[1, 1] / determinant
        inverse[0, 1] = -jacobian[0, 1] / determinant
        inverse[1, 0] = -jacobian[1, 0] / determinant
        inverse[1, 1] = jacobian[0, 0] / determinant
        return determinant
    for i in range(3):
        for j in range(3):
            # cofactor of J[j, i] gives (adj J)[i, j]
            r0, r1 = (j + 1) % 3, (j + 2) % 3
            c0, c1 = (i + 1) % 3, (i + 2) % 3
            inverse[i, j] = jacobian[r0, c0] * jacobian[r1, c1] - jacobian[r0, c1] * jacobian[r1, c0]
    determinant = jacobian[0, 0] * inverse[0, 0] + jacobian[0, 1] * inverse[1, 0] + jacobian[0, 2] * inverse[2, 0]
    for i in range(3):
        for j in range(3):
            inverse[i, j] /= determinant
    return determinant


@kernel
def _jacobian_at_point(coordinates, gradients_at_point, jacobian, inverse):
    """J[i, j] = dx_i / dxi_j = sum_a x_a,i dN_a/dxi_j for one element at one point; writes
    J and J^-1, returns det J."""
    node_count, dimension = coordinates.shape
    for i in range(dimension):
        for j in range(dimension):
            total = 0.0
            for a in range(node_count):
                total += coordinates[a, i] * gradients_at_point[a, j]
            jacobian[i, j] = total
    return _invert_jacobian(jacobian, inverse)


@kernel
def stiffness_kernel(
    element_coordinates, shape_gradients, weights, elasticity, strain_operator, thickness, stiffness_out
):
    """Element stiffness K_e = t sum_q w_q det J_q B_q^T D B_q, written into ``stiffness_out``.

    B[s, a dim + i] = sum_j P[s, i, j] dN_a/dx_j, dN_a/dx_j = sum_k dN_a/dxi_k (J^-1)[k, j]
    (Zienkiewicz & Taylor vol. 1, eqs. 2.10, 6.5).

    Parameters
    ----------
    element_coordinates : (n_elements, node_count, dim) node coordinates per element.
    shape_gradients : (n_points, node_count, dim) dN_a/dxi_k at the quadrature points.
    weights : (n_points,) quadrature weights.
    elasticity : (n_voigt, n_voigt) D.
    strain_operator : (n_voigt, dim, dim) P.
    thickness : (n_elements,) out-of-plane thickness (ones in 3D).
    stiffness_out : (n_elements, node_count dim, node_count dim), overwritten.
    """
    element_count, node_count, dimension = element_coordinates.shape
    voigt_count = strain_operator.shape[0]
    dof_count = node_count * dimension
    jacobian = np.empty((dimension, dimension))
    inverse = np.empty((dimension, dimension))
    gradients = np.empty((node_count, dimension))
    strain_displacement = np.empty((voigt_count, dof_count))
    stress_displacement = np.empty((voigt_count, dof_count))
    for element in range(element_count):
        stiffness = stiffness_out[element]
        stiffness[:, :] = 0.0
        coordinates = element_coordinates[element]
        for point in range(weights.shape[0]):
            determinant = _jacobian_at_point(coordinates, shape_gradients[point], jacobian, inverse)
            for a in range(node_count):
                for j in range(dimension):
                    total = 0.0
                    for k in range(dimension):
                        total += shape_gradients[point, a, k] * inverse[k, j]
                    gradients[a, j] = total
            strain_displacement[:, :] = 0.0
            for s in range(voigt_count):
                for i in range(dimension):
                    for j in range(dimension):
                        if strain_operator[s, i, j] != 0.0:
                            for a in range(node_count):
                                strain_displacement[s, a * dimension + i] += strain_operator[s, i, j] * gradients[a, j]
            for s in range(voigt_count):
                for m in range(dof_count):
                    total = 0.0
                    for r in range(voigt_count):
                        total += elasticity[s, r] * strain_displacement[r, m]
                    stress_displacement[s, m] = total
            factor = weights[point] * determinant * thickness[element]
            for m in range(dof_count):
                for n in range(dof_count):
                    total = 0.0
                    for s in range(voigt_count):
                        total += strain_displacement[s, m] * stress_displacement[s, n]
                    stiffness[m, n] += factor * total


@kernel
def mass_kernel(element_coordinates, shape_values, shape_gradients, weights, density_thickness, mass_out):
    """Consistent element mass M_e[a dim + i, b dim + j] = delta_ij rho t sum_q w_q det J_q
    N_a N_b (Zienkiewicz & Taylor vol. 1, eq. 17.20), written into ``mass_out``.

    Parameters
    ----------
    element_coordinates : (n_elements, node_count, dim).
    shape_values : (n_points, node_count) N_a at the quadrature points.
    shape_gradients : (n_points, node_count, dim) dN_a/dxi_k at the same points.
    weights : (n_points,).
    density_thickness : (n_elements,) rho t (rho in 3D).
    mass_out : (n_elements, node_count dim, node_count dim), overwritten.
    """
    element_count, node_count, dimension = element_coordinates.shape
    jacobian = np.empty((dimension, dimension))
    inverse = np.empty((dimension, dimension))
    for element in range(element_count):
        mass = mass_out[element]
        mass[:, :] = 0.0
        coordinates = element_coordinates[element]
        for point in range(weights.shape[0]):
            determinant = _jacobian_at_point(coordinates, shape_gradients[point], jacobian, inverse)
            factor = weights[point] * determinant * density_thickness[element]
            for a in range(node_count):
                for b in range(node_count):
                    entry = factor * shape_values[point, a] * shape_values[point, b]
                    for i in range(dimension):
                        mass[a * dimension + i, b * dimension + i] += entry


def jacobians(element_coordinates, shape_gradients) -> np.ndarray:
    """J[e, q, i, j] = dx_i/dxi_j = sum_a x_{e a i} dN_a/dxi_j (q), shape (n_e, n_q, dim, dim)."""
    return np.einsum("eai,qaj->eqij", element_coordinates, shape_gradients)


def stiffness_einsum(
    element_coordinates, shape_gradients, weights, elasticity, strain_operator, thickness
) -> np.ndarray:
    """``stiffness_kernel``'s K_e vectorised over the elements (einsum); returns (n_elements, n_dof, n_dof)."""
    element_count, node_count, dimension = element_coordinates.shape
    jacobian = jacobians(element_coordinates, shape_gradients)
    determinant = np.linalg.det(jacobian)
    gradients = np.einsum("qak,eqkj->eqaj", shape_gradients, np.linalg.inv(jacobian))
    strain_displacement = np.einsum("sij,eqaj->eqsai", strain_operator, gradients).reshape(
        element_count, len(weights), strain_operator.shape[0], node_count * dimension
    )
    return np.einsum(
        "q,eq,e,eqsm,sr,eqrn->emn",
        weights,
        determinant,
        thickness,
        strain_displacement,
        elasticity,
        strain_displacement,
        optimize=True,
    )


def mass_einsum(element_coordinates, shape_values, shape_gradients, weights, density_thickness) -> np.ndarray:
    """``mass_kernel``'s M_e vectorised over the elements (einsum); returns (n_elements, n_dof, n_dof)."""
    element_count, node_count, dimension = element_coordinates.shape
    determinant = np.linalg.det(jacobians(element_coordinates, shape_gradients))
    scalar_mass = np.einsum(
        "q,eq,e,qa,qb->eab", weights, determinant, density_thickness, shape_values, shape_values, optimize=True
    )
    return np.einsum("eab,ij->eaibj", scalar_mass, np.eye(dimension)).reshape(
        element_count, node_count * dimension, node_count * dimension
    )


def kernel_arguments(element_type: ElementType, rule: QuadratureRule):
    """Shape values (n_q, node_count) and natural gradients (n_q, node_count, dim) at the
    points of ``rule``, as contiguous float64 arrays for the kernels."""
    return (
        np.ascontiguousarray(element_type.shape_functions(rule.points)),
        np.ascontiguousarray(element_type.shape_gradients(rule.points)),
    )


def element_stiffness_matrices(
    element_coordinates, element_type, elasticity, thickness, engine: str = "numba"
) -> np.ndarray:
    """Stiffness of every element (``stiffness_kernel``; ``engine`` ``'numba'`` or ``'python'``),
    shape (n_elements, n_dof, n_dof)."""
    element_type = get_element_type(element_type)
    _, gradients = kernel_arguments(element_type, element_type.stiffness_rule)
    out = np.empty((len(element_coordinates), element_type.dof_count, element_type.dof_count))
    select(stiffness_kernel, engine)(
        np.ascontiguousarray(element_coordinates, dtype=float),
        gradients,
        element_type.stiffness_rule.weights,
        np.ascontiguousarray(elasticity),
        element_type.strain_operator,
        np.ascontiguousarray(thickness, dtype=float),
        out,
    )
    return out


def element_mass_matrices(element_coordinates, element_type, density_thickness, engine: str = "numba") -> np.ndarray:
    """Consistent mass of every element (``mass_kernel``; ``engine`` ``'numba'`` or ``'python'``),
    shape (n_elements, n_dof, n_dof)."""
    element_type = get_element_type(element_type)
    values, gradients = kernel_arguments(element_type, element_type.mass_rule)
    out = np.empty((len(element_coordinates), element_type.dof_count, element_type.dof_count))
    select(mass_kernel, engine)(
        np.ascontiguousarray(element_coordinates, dtype=float),
        values,
        gradients,
        element_type.mass_rule.weights,
        np.ascontiguousarray(density_thickness, dtype=float),
        out,
    )
    return out
