"""Exact rigid link of the bore nodes to a central virtual node (master-slave elimination).

Every bore node i follows the central node with small-rotation kinematics
u_i = u_c + theta x (x_i - x_c) ([Bruzzone-NLROM]; Cook et al., Concepts and Applications of FEA,
sec. 9.4 on constraint elimination). The full mesh DoFs are u = T q, with
q = [free (non-bore) node DoFs in node order, interleaved..., central DoFs], central DoFs
2D (u, v, theta_z), 3D (u, v, w, theta_x, theta_y, theta_z). The reduced matrices are
K_r = T^T K T, M_r = T^T M T. Boundary conditions on the central node remove held central DoFs
(columns of T) and may add bearing springs; the gear axis is z.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from nlrom.fe.rigid_body import rigid_body_modes

BOUNDARY_CONDITIONS = ("fixed", "free-rotation", "bearing")
CENTRAL_DOF_NAMES = {2: ("u", "v", "theta_z"), 3: ("u", "v", "w", "theta_x", "theta_y", "theta_z")}


def rigid_link_transformation(nodes, bore_nodes, centre) -> tuple:
    """Transformation T (CSR, (n_nodes dim, n_free dim + n_central)) with u = T q.

    Returns (T, free_nodes): free_nodes are the mesh nodes not in ``bore_nodes``, ascending,
    in the order their DoFs take in q; the central DoFs are the last 3 (2D) or 6 (3D).
    """
    nodes = np.asarray(nodes, dtype=float)
    node_count, dimension = nodes.shape
    bore_nodes = np.asarray(bore_nodes)
    if bore_nodes.ndim != 1 or len(bore_nodes) == 0 or not np.issubdtype(bore_nodes.dtype, np.integer):
        raise ValueError("bore_nodes must be a non-empty 1D array of node indices")
    if bore_nodes.min() < 0 or bore_nodes.max() >= node_count:
        raise ValueError(f"bore_nodes must lie in [0, {node_count - 1}]")
    if len(np.unique(bore_nodes)) != len(bore_nodes):
        raise ValueError("bore_nodes contains repeated indices")
    free_nodes = np.setdiff1d(np.arange(node_count), bore_nodes)
    free_dof_count = len(free_nodes) * dimension
    components = np.arange(dimension)

    free_rows = (free_nodes[:, None] * dimension + components).ravel()
    free_columns = np.arange(free_dof_count)

    rigid = rigid_body_modes(nodes[bore_nodes], centre)  # (n_bore, dim, n_central)
    central_count = rigid.shape[2]
    bore_rows = np.broadcast_to((bore_nodes[:, None] * dimension + components)[:, :, None], rigid.shape)
    bore_columns = np.broadcast_to(free_dof_count + np.arange(central_count), rigid.shape)
    nonzero = rigid != 0.0

    transformation = sp.coo_matrix(
        (
            np.concatenate([np.ones(free_dof_count), rigid[nonzero]]),
            (np.concatenate([free_rows, bore_rows[nonzero]]), np.concatenate([free_columns, bore_columns[nonzero]])),
        ),
        shape=(node_count * dimension, free_dof_count + central_count),
    ).tocsr()
    return transformation, free_nodes


def _positive_values(values, count, name):
    values = np.asarray(values, dtype=float)
    if values.shape != (count,) or not np.all(np.isfinite(values)) or np.any(values <= 0.0):
        raise ValueError(f"{name} must be {count} finite values > 0, got {values}")
    return values


def kept_central_dofs(dimension, boundary_condition, bearing_stiffness=None, tilt_stiffness=None) -> tuple:
    """Central DoFs left free by a boundary condition and the spring on each.

    - 'fixed': none.
    - 'free-rotation': theta_z only, no spring.
    - 'bearing': translations with springs ``bearing_stiffness`` (dim values, N/m) and
      theta_z free; in 3D the tilts theta_x, theta_y are held unless ``tilt_stiffness``
      (2 values, N m/rad) gives them springs.

    Returns (indices into the central DoFs, spring stiffness per kept DoF).
    """
    if boundary_condition not in BOUNDARY_CONDITIONS:
        raise ValueError(f"boundary_condition must be one of {BOUNDARY_CONDITIONS}, got {boundary_condition!r}")
    rotation_z = len(CENTRAL_DOF_NAMES[dimension]) - 1
    if boundary_condition != "bearing":
        if bearing_stiffness is not None or tilt_stiffness is not None:
            raise ValueError("bearing_stiffness and tilt_stiffness apply to 'bearing' only")
        kept = [] if boundary_condition == "fixed" else [rotation_z]
        return np.array(kept, dtype=np.int64), np.zeros(len(kept))
    if bearing_stiffness is None:
        raise ValueError("boundary_condition 'bearing' needs bearing_stiffness")
    springs = list(_positive_values(bearing_stiffness, dimension, "bearing_stiffness"))
    kept = list(range(dimension))
    if tilt_stiffness is not None:
        if dimension == 2:
            raise ValueError("tilt_stiffness applies to 3D models only")
        springs += list(_positive_values(tilt_stiffness, 2, "tilt_stiffness"))
        kept += [3, 4]
    return np.array(kept + [rotation_z], dtype=np.int64), np.array(springs + [0.0])


@dataclass(frozen=True)
class CentralNodeModel:
    """Stiffness and mass reduced onto free nodes + central node, with the central BC applied.

    Attributes
    ----------
    stiffness, mass : CSR (n_reduced, n_reduced), K_r = T^T K T (+ bearing springs),
        M_r = T^T M T.
    transformation : CSR (n_nodes dim, n_reduced), full DoFs u = T q.
    free_nodes, bore_nodes : node indices.
    centre : (dim,) central node position.
    central_dof_names : names of the central DoFs kept in q (the last entries of q).
    """

    stiffness: sp.csr_matrix
    mass: sp.csr_matrix
    transformation: sp.csr_matrix
    free_nodes: np.ndarray
    bore_nodes: np.ndarray
    centre: np.ndarray
    central_dof_names: tuple

    @property
    def dimension(self) -> int:
        return len(self.centre)

    @property
    def central_dofs(self) -> dict:
        """Index in q of each kept central DoF, by name."""
        first = self.stiffness.shape[0] - len(self.central_dof_names)
        return {name: first + k for k, name in enumerate(self.central_dof_names)}

    def full_displacements(self, reduced) -> np.ndarray:
        """Nodal displacements of all mesh nodes from reduced vectors.

        ``reduced`` (n_reduced,) gives (n_nodes, dim); (n_reduced, n_vectors) gives
        (n_vectors, n_nodes, dim).
        """
        full = self.transformation @ np.asarray(reduced)
        if full.ndim == 1:
            return full.reshape(-1, self.dimension)
        return full.T.reshape(full.shape[1], -1, self.dimension)


def reduce_to_central_node(
    nodes,
    stiffness,
    mass,
    bore_nodes,
    centre,
    boundary_condition="free-rotation",
    bearing_stiffness=None,
    tilt_stiffness=None,
) -> CentralNodeModel:
    """Tie ``bore_nodes`` rigidly to a central node at ``centre`` and apply its BC.

    Parameters
    ----------
    nodes : (n_nodes, dim) coordinates, as used to assemble K and M.
    stiffness, mass : sparse (n_nodes dim, n_nodes dim), DoF node * dim + component.
    bore_nodes : node indices tied to the central node.
    centre : (dim,) central node position (on the gear axis z).
    boundary_condition : 'fixed', 'free-rotation' (default; only theta_z free, [Bruzzone-NLROM]) or
        'bearing' (see ``kept_central_dofs``).
    bearing_stiffness, tilt_stiffness : springs for 'bearing'.
    """
    nodes = np.asarray(nodes, dtype=float)
    dimension = stiffness.shape[0] // len(nodes)
    if dimension == 2 and nodes.shape[1] == 3 and not np.any(nodes[:, 2]):
        nodes = nodes[:, :2]
    if nodes.shape[1] != dimension or stiffness.shape != (nodes.size, nodes.size) or mass.shape != stiffness.shape:
        raise ValueError(
            f"stiffness {stiffness.shape} and mass {mass.shape} do not match "
            f"{len(nodes)} nodes with {nodes.shape[1]} coordinates"
        )
    kept, springs = kept_central_dofs(dimension, boundary_condition, bearing_stiffness, tilt_stiffness)
    full_transformation, free_nodes = rigid_link_transformation(nodes, bore_nodes, centre)
    free_dof_count = len(free_nodes) * dimension
    columns = np.concatenate([np.arange(free_dof_count), free_dof_count + kept])
    transformation = full_transformation[:, columns].tocsr()
    reduced_stiffness = (transformation.T @ stiffness @ transformation).tocsr()
    reduced_stiffness += sp.diags(np.concatenate([np.zeros(free_dof_count), springs]))
    reduced_mass = (transformation.T @ mass @ transformation).tocsr()
    return CentralNodeModel(
        stiffness=reduced_stiffness.tocsr(),
        mass=reduced_mass,
        transformation=transformation,
        free_nodes=free_nodes,
        bore_nodes=np.asarray(bore_nodes),
        centre=np.asarray(centre, dtype=float),
        central_dof_names=tuple(CENTRAL_DOF_NAMES[dimension][k] for k in kept),
    )
