"""Modal analysis (shift-invert Lanczos), MAC, and rigid-body mass properties.

Generalised eigenproblem K phi = omega^2 M phi, solved with ARPACK (scipy eigsh) in
shift-invert mode about sigma < 0: the eigenvalues nearest a negative shift are the smallest
ones, rigid modes (omega = 0) included, and K - sigma M stays positive definite for a free body.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from nlrom.fe.rigid_body import rigid_body_modes
from nlrom.fe.solver import LARGE_SYSTEM_DOFS, DirectSolver

DEFAULT_RELATIVE_SHIFT = 1e-6


@dataclass(frozen=True)
class ModalResult:
    """Lowest modes of (K, M), ascending.

    Attributes
    ----------
    eigenvalues : (n_modes,) omega^2 [rad^2/s^2]; rigid modes give round-off around 0.
    frequencies_hz : (n_modes,) f = sqrt(max(omega^2, 0)) / (2 pi).
    mode_shapes : (n_dofs, n_modes) in the coordinates of K and M, mass-normalised
        (phi^T M phi = I), sign fixed so the largest-magnitude entry is positive.
    """

    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    mode_shapes: np.ndarray

    def nodal_mode_shapes(self, dimension: int, transformation=None) -> np.ndarray:
        """Mode shapes on all mesh nodes, (n_modes, n_nodes, dim).

        ``transformation`` T maps the solved coordinates to mesh DoFs (u = T q, e.g.
        ``CentralNodeModel.transformation``); None when K, M were the mesh matrices.
        """
        full = self.mode_shapes if transformation is None else transformation @ self.mode_shapes
        return full.T.reshape(full.shape[1], -1, dimension)


def default_shift(stiffness, mass) -> float:
    """sigma = -1e-6 trace(K) / trace(M): negative, small against the mesh's highest
    omega^2 (of order diag K / diag M), so K - sigma M is well conditioned for a free body."""
    return -DEFAULT_RELATIVE_SHIFT * stiffness.diagonal().sum() / mass.diagonal().sum()


def modal_analysis(stiffness, mass, mode_count: int, shift=None, progress=None, solver: str = "auto") -> ModalResult:
    """The ``mode_count`` lowest modes of K phi = omega^2 M phi.

    Parameters
    ----------
    stiffness, mass : sparse symmetric (n, n); M positive definite.
    mode_count : number of modes, 1 <= mode_count < n.
    shift : sigma [rad^2/s^2] of the shift-invert; default ``default_shift`` (< 0). A shift
        >= 0 with a rigid mode present makes K - sigma M singular.
    progress : optional callable(message: str), told when the factorisation is done, every
        50 solves, and at the end. The library itself never prints.
    solver : the factorisation of K - sigma M (:class:`nlrom.fe.solver.DirectSolver`):
        ``"auto"`` (Pardiso, by Cholesky when sigma < 0, from
        ``nlrom.fe.solver.LARGE_SYSTEM_DOFS`` DoFs on where it is installed, else SuperLU),
        ``"pardiso"`` or ``"superlu"``.

    Returns
    -------
    ModalResult, mass-normalised (Bathe, Finite Element Procedures, sec. 10.2.1).
    """
    stiffness, mass = sp.csc_matrix(stiffness), sp.csc_matrix(mass)
    dof_count = stiffness.shape[0]
    if stiffness.shape != (dof_count, dof_count) or mass.shape != stiffness.shape:
        raise ValueError(f"stiffness {stiffness.shape} and mass {mass.shape} must be square and of the same size")
    if not 1 <= mode_count < dof_count:
        raise ValueError(f"mode_count must lie in [1, {dof_count - 1}], got {mode_count}")
    notify = progress if progress is not None else (lambda message: None)
    sigma = default_shift(stiffness, mass) if shift is None else float(shift)

    factor = DirectSolver(stiffness - sigma * mass, solver, positive_definite=sigma < 0, large_from=LARGE_SYSTEM_DOFS)
    notify(f"factorised K - sigma M ({dof_count} DoFs, sigma = {sigma:.4g}, {factor.method})")
    solve_count = 0

    def solve(vector):
        nonlocal solve_count
        solve_count += 1
        if solve_count % 50 == 0:
            notify(f"{solve_count} shift-invert solves")
        return factor.solve(np.asarray(vector, dtype=float).ravel())

    inverse = spla.LinearOperator((dof_count, dof_count), matvec=solve, dtype=float)
    # a fixed start vector: ARPACK's random one makes runs differ, and rotates degenerate pairs
    start = np.random.default_rng(0).standard_normal(dof_count)
    eigenvalues, shapes = spla.eigsh(stiffness, k=mode_count, M=mass, sigma=sigma, OPinv=inverse, which="LM", v0=start)
    order = np.argsort(eigenvalues)
    eigenvalues, shapes = eigenvalues[order], shapes[:, order]
    # M-orthonormalise (ARPACK's B-orthogonality is only to its tolerance; within degenerate
    # pairs this is Gram-Schmidt in the M inner product): Phi <- Phi L^-T, L L^T = Phi^T M Phi.
    cholesky = np.linalg.cholesky(shapes.T @ (mass @ shapes))
    shapes = scipy.linalg.solve_triangular(cholesky, shapes.T, lower=True).T
    largest = np.abs(shapes).argmax(axis=0)
    shapes *= np.sign(shapes[largest, np.arange(mode_count)])
    notify(f"{mode_count} modes after {solve_count} solves")
    return ModalResult(
        eigenvalues=eigenvalues,
        frequencies_hz=np.sqrt(np.clip(eigenvalues, 0.0, None)) / (2 * np.pi),
        mode_shapes=shapes,
    )


def modal_assurance_criterion(modes_a, modes_b, weighting=None) -> np.ndarray:
    """MAC_ij = |a_i^T W b_j|^2 / ((a_i^T W a_i)(b_j^T W b_j)), W = I unless ``weighting``.

    (Allemang & Brown 1982.) ``modes_a`` (n, n_a) and ``modes_b`` (n, n_b), or 1D vectors;
    returns (n_a, n_b).
    """
    a = np.asarray(modes_a, dtype=float).reshape(len(modes_a), -1)
    b = np.asarray(modes_b, dtype=float).reshape(len(modes_b), -1)
    weighted_a = a if weighting is None else weighting @ a
    weighted_b = b if weighting is None else weighting @ b
    cross = a.T @ weighted_b
    return cross**2 / np.outer(np.einsum("ij,ij->j", a, weighted_a), np.einsum("ij,ij->j", b, weighted_b))


def _quadratic_form(matrix, field) -> float:
    vector = field.ravel()
    if matrix.shape != (vector.size, vector.size):
        raise ValueError(
            f"mass matrix {matrix.shape} does not match {field.shape[0]} nodes "
            f"with {field.shape[1]} coordinates (pass 2D nodes without z)"
        )
    return float(vector @ (matrix @ vector))


def total_mass(mass, nodes) -> float:
    """m = r^T M r with r the unit rigid translation along x [kg]."""
    nodes = np.asarray(nodes, dtype=float)
    return _quadratic_form(mass, rigid_body_modes(nodes, np.zeros(nodes.shape[1]))[:, :, 0])


def polar_moment_of_inertia(mass, nodes, centre) -> float:
    """J_z = r^T M r with r the rigid rotation about z through ``centre``, r_i = e_z x
    (x_i - centre) [kg m^2]."""
    return _quadratic_form(mass, rigid_body_modes(nodes, centre)[:, :, -1])
