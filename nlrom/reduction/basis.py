"""Craig-Bampton basis of one body (2D, or 3D with the hub's other central DoFs held) at one
mesh position.

Coordinates of the full model: the free-node DoFs u_i (hub ``free-rotation``; with the hub on
bearing springs also the hub's two translations, after them) and the central rotation theta
(last). Masters ("interface") at position z:

* theta, the central-node rotation (torque acts there, [Bruzzone-NLROM]);
* one coordinate per tooth pair in contact at z and flank: the strip-weighted normal
  displacement q_c = w^T u_i of the contact point (the same measure the LTCA uses,
  :mod:`nlrom.contact.compliance`), the DoF the contact spring acts on;
* the auxiliary observed nodes (MoGeSeC, :mod:`nlrom.reduction.mogesec`), both DoFs each.

With W the interface columns (n_i x m), A = K_ii^-1 W the attachment modes (one
factorisation of the hub-fixed stiffness K_ii serves every position) and F_c = W^T A:

    Psi_c     = A F_c^-1                  constraint modes, W^T Psi_c = I,
    Psi_theta = r - Psi_c (W^T r)         r the rigid rotation, W^T Psi_theta = 0,
    Phi'      = Phi - Psi_c (W^T Phi)     hub-fixed normal modes with the interface held,

u = T q, q = [theta, q_c, eta], T = [[Psi_theta, Psi_c, Phi'], [1, 0, 0]]. This is a
Craig-Bampton basis (Craig & Bampton 1968) whose interior modes are the position-independent
hub-fixed modes Phi with their interface motion removed, instead of a constrained eigenproblem
per position: the span is that of {r, attachment modes, Phi}, so static loads at the masters are
reproduced exactly, and one eigen solve per body serves all positions. The interface
coordinates are the physical contact displacements, as the stepper needs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from nlrom.fe.body_model import BodyModel
from nlrom.fe.modal import modal_analysis
from nlrom.fe.rigid_body import axial_rotation_field
from nlrom.fe.solver import LARGE_SYSTEM_DOFS, DirectSolver


@dataclass
class BodyOperators:
    """What every position of one body needs: hub-fixed factorisation, modes, rigid rotation."""

    name: str
    stiffness: sp.csr_matrix  #: K with theta free (n_i + 1)
    mass: sp.csr_matrix
    factor: object  #: factorisation of K_ii (splu in 2D, DirectSolver in 3D)
    modes: np.ndarray  #: (n_i, k) hub-fixed, mass-normalised
    mode_frequencies_Hz: np.ndarray
    rigid_rotation: np.ndarray  #: (n_i,) u_i of theta = 1
    free_model: BodyModel  #: the free-rotation body (mesh, transformation to mesh DoFs)

    @property
    def interior_dofs(self) -> int:
        return self.stiffness.shape[0] - 1


def body_operators(free: BodyModel, fixed: BodyModel | None, cutoff_Hz: float, min_modes: int = 0) -> BodyOperators:
    """Factorise K_ii and compute the hub-fixed modes below ``cutoff_Hz`` (at least
    ``min_modes``), never splitting a degenerate pair (cyclic symmetry). ``fixed`` None: the
    interior is the free model without its rotation theta (last DoF), e.g. a hub on bearing
    springs, whose two translations are then interior DoFs after the free nodes'."""
    if fixed is None:
        k_ii, m_ii = free.central.stiffness.tocsr()[:-1, :-1], free.central.mass.tocsr()[:-1, :-1]
    else:
        k_ii, m_ii = fixed.central.stiffness, fixed.central.mass
    largest = k_ii.shape[0] - 1
    count = max(min_modes, 12) + 4
    while True:
        result = modal_analysis(k_ii, m_ii, min(count, largest))
        freqs = result.frequencies_hz
        keep = max(int(np.sum(freqs <= cutoff_Hz)), min_modes)
        while 0 < keep < len(freqs) and freqs[keep] - freqs[keep - 1] <= 1e-6 * freqs[keep]:
            keep += 1  # complete a degenerate pair
        if keep < len(freqs) or count >= largest:
            break
        count *= 2
    rigid = axial_rotation_field(free.mesh.nodes[free.central.free_nodes])
    rigid = np.concatenate([rigid, np.zeros(k_ii.shape[0] - len(rigid))])  # the hub does not translate
    factor = (
        spla.splu(k_ii.tocsc())
        if free.mesh.dim == 2  # SuperLU, bit for bit as before
        else DirectSolver(k_ii, "auto", positive_definite=True, large_from=LARGE_SYSTEM_DOFS)
    )
    return BodyOperators(
        name=free.mesh.name,
        stiffness=free.central.stiffness.tocsr(),
        mass=free.central.mass.tocsr(),
        factor=factor,
        modes=result.mode_shapes[:, :keep],
        mode_frequencies_Hz=freqs[:keep],
        rigid_rotation=rigid,
        free_model=free,
    )


@dataclass(frozen=True)
class PositionBasis:
    """T (n_i + 1, 1 + m + k) and the reduced K, M of one body at one position."""

    transformation: np.ndarray
    stiffness: np.ndarray
    mass: np.ndarray
    interface_flexibility: np.ndarray  #: F_c = W^T K_ii^-1 W (hub held)
    rigid_interface: np.ndarray  #: W^T r, interface displacement of a unit rotation


def position_basis(ops: BodyOperators, interface: sp.csc_matrix) -> PositionBasis:
    """Craig-Bampton basis for the interface columns W (n_i x m) (module docstring)."""
    w = interface.toarray() if sp.issparse(interface) else np.asarray(interface)
    attachment = ops.factor.solve(w)
    flexibility = w.T @ attachment
    flexibility = 0.5 * (flexibility + flexibility.T)
    constraint = np.linalg.solve(flexibility, attachment.T).T  # A F_c^-1
    rigid_interface = w.T @ ops.rigid_rotation
    psi_theta = ops.rigid_rotation - constraint @ rigid_interface
    interior = ops.modes - constraint @ (w.T @ ops.modes)
    n_i, m, k = ops.interior_dofs, w.shape[1], ops.modes.shape[1]
    t = np.zeros((n_i + 1, 1 + m + k))
    t[:n_i, 0] = psi_theta
    t[n_i, 0] = 1.0
    t[:n_i, 1 : 1 + m] = constraint
    t[:n_i, 1 + m :] = interior
    stiffness = t.T @ (ops.stiffness @ t)
    mass = t.T @ (ops.mass @ t)
    return PositionBasis(
        transformation=t,
        stiffness=0.5 * (stiffness + stiffness.T),
        mass=0.5 * (mass + mass.T),
        interface_flexibility=flexibility,
        rigid_interface=rigid_interface,
    )
