"""Displacements at arbitrary points of a 2D tri6 mesh (for post-processing a static solution)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def tri6_shape_values(l0, l1, l2) -> np.ndarray:
    """Quadratic triangle shape functions at barycentric (l0, l1, l2), VTK order
    (corners, then mid-edges 01, 12, 20): (..., 6)."""
    return np.stack(
        [l0 * (2 * l0 - 1), l1 * (2 * l1 - 1), l2 * (2 * l2 - 1), 4 * l0 * l1, 4 * l1 * l2, 4 * l2 * l0], axis=-1
    )


def displacement_at(mesh, displacement: np.ndarray, points: np.ndarray, candidates: int = 12) -> np.ndarray:
    """u at ``points`` (m, 2) from nodal ``displacement`` (n_nodes, 2) of a tri6 ``mesh``.

    Each point is located in one of the ``candidates`` elements with the nearest centroids by
    its barycentric coordinates on the corner triangle; the element's shape functions then
    interpolate. Exact for straight-sided elements (every element off the curved boundary).
    Raises ValueError for a point outside the mesh."""
    if mesh.element_type != "tri6":
        raise ValueError(f"displacement_at interpolates tri6 meshes, not {mesh.element_type}")
    points = np.atleast_2d(np.asarray(points, dtype=float))
    corners = mesh.nodes[mesh.elements[:, :3], :2]  # (ne, 3, 2)
    _, nearest = cKDTree(corners.mean(axis=1)).query(points, k=min(candidates, len(corners)))
    a, b, c = (corners[nearest, k] for k in range(3))  # (m, candidates, 2)
    v0, v1, v2 = b - a, c - a, points[:, None, :] - a
    det = v0[..., 0] * v1[..., 1] - v0[..., 1] * v1[..., 0]
    l1 = (v2[..., 0] * v1[..., 1] - v2[..., 1] * v1[..., 0]) / det
    l2 = (v0[..., 0] * v2[..., 1] - v0[..., 1] * v2[..., 0]) / det
    l0 = 1.0 - l1 - l2
    inside = np.minimum(np.minimum(l0, l1), l2)  # >= 0 inside the corner triangle
    best = np.argmax(inside, axis=1)
    rows = np.arange(len(points))
    if np.any(inside[rows, best] < -1e-9):
        raise ValueError(f"point {points[np.argmin(inside[rows, best])]} lies outside the mesh")
    element = nearest[rows, best]
    shape = tri6_shape_values(l0[rows, best], l1[rows, best], l2[rows, best])  # (m, 6)
    return np.einsum("mk,mkc->mc", shape, displacement[mesh.elements[element]])
