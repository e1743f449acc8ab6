"""Small-displacement rigid-body fields of a set of nodes."""

import numpy as np


def rigid_body_modes(nodes, centre) -> np.ndarray:
    """Rigid-body displacement fields, shape (n_nodes, dim, n_rigid).

    Columns: the dim unit translations, then small rotations theta about axes through
    ``centre``, u = theta e_k x (x - centre): 2D only k = z (n_rigid = 3), 3D k = x, y, z
    (n_rigid = 6).

    Parameters
    ----------
    nodes : (n_nodes, dim) coordinates, dim 2 or 3.
    centre : (dim,) point on the rotation axes.
    """
    nodes = np.asarray(nodes, dtype=float)
    dimension = nodes.shape[1]
    if dimension not in (2, 3):
        raise ValueError(f"nodes must have 2 or 3 columns, got {nodes.shape}")
    centre = np.asarray(centre, dtype=float)
    if centre.shape != (dimension,):
        raise ValueError(f"centre must have shape ({dimension},), got {centre.shape}")
    arm = np.zeros((len(nodes), 3))
    arm[:, :dimension] = nodes - centre
    axes = np.eye(3)[2:] if dimension == 2 else np.eye(3)
    rotations = np.stack([np.cross(axis, arm)[:, :dimension] for axis in axes], axis=-1)
    translations = np.broadcast_to(np.eye(dimension), (len(nodes), dimension, dimension))
    return np.concatenate([translations, rotations], axis=-1)


def axial_rotation_field(nodes) -> np.ndarray:
    """Interleaved nodal displacements of a unit rotation about the z axis through the origin,
    (-y, x) in 2D and (-y, x, 0) in 3D: the last column of :func:`rigid_body_modes`."""
    nodes = np.asarray(nodes, dtype=float)
    return rigid_body_modes(nodes, np.zeros(nodes.shape[1]))[:, :, -1].ravel()
