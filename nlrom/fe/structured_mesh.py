"""Structured quadratic simplex meshes (tri6, tet10) of boxes and annuli, for tests and tools.

Each grid cell is split into dim! simplices by Kuhn's triangulation (one simplex per ordering
of the axes, walking from the cell's lowest corner), which is conforming when every cell is
split the same way. Nodes live on a lattice of half the cell size, so a mid-edge node is the
lattice point halfway between its corners and neighbours share it without a search.
"""

from itertools import permutations

import numpy as np

from nlrom.fe.elements import get_element_type


def _kuhn_cell_simplices(dimension: int) -> np.ndarray:
    """Corner offsets (dim!, dim + 1, dim) of the Kuhn simplices of the unit cell."""
    simplices = []
    for order in permutations(range(dimension)):
        vertex = np.zeros(dimension, dtype=np.int64)
        path = [vertex.copy()]
        for axis in order:
            vertex[axis] += 1
            path.append(vertex.copy())
        simplices.append(path)
    return np.array(simplices)


def lattice_simplex_mesh(divisions, element_type, periodic_axis=None) -> tuple:
    """Quadratic simplex mesh of the integer box prod [0, divisions[k]] in lattice units.

    Returns (half_lattice_nodes, elements): node coordinates in units of half a cell
    (integers, (n_nodes, dim)) and element connectivity in VTK order. With
    ``periodic_axis`` = k, coordinate k wraps (index 2 divisions[k] is index 0). Corner orders
    are left as Kuhn gives them; orientation is fixed by the caller after mapping.
    """
    element_type = get_element_type(element_type)
    dimension = element_type.dimension
    divisions = np.asarray(divisions, dtype=np.int64)
    cell_origins = np.stack(np.meshgrid(*[np.arange(n) for n in divisions], indexing="ij"), axis=-1).reshape(
        -1, dimension
    )
    corners = 2 * (cell_origins[:, None, None, :] + _kuhn_cell_simplices(dimension)[None])
    corners = corners.reshape(-1, dimension + 1, dimension)
    first, second = np.array(element_type.edges).T
    mids = (corners[:, first] + corners[:, second]) // 2
    element_lattice = np.concatenate([corners, mids], axis=1)
    if periodic_axis is not None:
        element_lattice[..., periodic_axis] %= 2 * divisions[periodic_axis]
    half_lattice_nodes, elements = np.unique(element_lattice.reshape(-1, dimension), axis=0, return_inverse=True)
    return half_lattice_nodes, elements.reshape(len(element_lattice), -1).astype(np.int64)


def orient_positively(nodes, elements, element_type) -> np.ndarray:
    """Reorder corners 1 and 2 (and the mid-edge nodes with them) of elements whose corner
    simplex has negative signed volume, so that det J > 0 on straight-sided elements."""
    element_type = get_element_type(element_type)
    corners = nodes[elements[:, : element_type.dimension + 1]]
    signed_volume = np.linalg.det(corners[:, 1:] - corners[:, :1])
    swapped_corners = [0, 2, 1] + list(range(3, element_type.dimension + 1))
    edge_position = {frozenset(edge): k for k, edge in enumerate(element_type.edges)}
    swapped_mids = [
        element_type.dimension + 1 + edge_position[frozenset((swapped_corners[i], swapped_corners[j]))]
        for i, j in element_type.edges
    ]
    permutation = np.array(swapped_corners + swapped_mids)
    elements = elements.copy()
    negative = signed_volume < 0.0
    elements[negative] = elements[negative][:, permutation]
    return elements


def box_mesh(lengths, divisions, element_type) -> tuple:
    """Structured mesh of the box prod [0, lengths[k]]: (nodes (n, dim), elements)."""
    half_lattice_nodes, elements = lattice_simplex_mesh(divisions, element_type)
    nodes = half_lattice_nodes * (np.asarray(lengths, float) / (2 * np.asarray(divisions)))
    return nodes, orient_positively(nodes, elements, element_type)


def annulus_mesh(inner_radius, outer_radius, radial_divisions, circumferential_divisions) -> tuple:
    """Structured tri6 mesh of the annulus inner_radius <= r <= outer_radius, centred at 0.

    A (r, theta) lattice mesh mapped by x = r cos(theta), y = r sin(theta); mid-edge nodes are
    mapped too, so circumferential edges follow the circles (their mid-nodes lie on them).
    Returns (nodes (n, 2), elements (n_elements, 6)).
    """
    if not 0.0 < inner_radius < outer_radius:
        raise ValueError(f"radii must satisfy 0 < inner_radius < outer_radius, got {inner_radius}, {outer_radius}")
    half_lattice_nodes, elements = lattice_simplex_mesh(
        (radial_divisions, circumferential_divisions), "tri6", periodic_axis=1
    )
    radius = inner_radius + half_lattice_nodes[:, 0] * ((outer_radius - inner_radius) / (2 * radial_divisions))
    angle = half_lattice_nodes[:, 1] * (np.pi / circumferential_divisions)
    nodes = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    return nodes, orient_positively(nodes, elements, "tri6")


def annular_plate_mesh(
    inner_radius, outer_radius, thickness, radial_divisions, circumferential_divisions, axial_divisions=1
) -> tuple:
    """Structured tet10 mesh of the annular plate inner_radius <= r <= outer_radius,
    0 <= z <= thickness: the (r, theta, z) lattice mesh mapped like :func:`annulus_mesh`.
    Returns (nodes (n, 3), elements (n_elements, 10))."""
    if not (0.0 < inner_radius < outer_radius and thickness > 0):
        raise ValueError(
            "radii and thickness must satisfy 0 < inner_radius < outer_radius, thickness > 0, got "
            f"{inner_radius}, {outer_radius}, {thickness}"
        )
    half_lattice_nodes, elements = lattice_simplex_mesh(
        (radial_divisions, circumferential_divisions, axial_divisions), "tet10", periodic_axis=1
    )
    radius = inner_radius + half_lattice_nodes[:, 0] * ((outer_radius - inner_radius) / (2 * radial_divisions))
    angle = half_lattice_nodes[:, 1] * (np.pi / circumferential_divisions)
    z = half_lattice_nodes[:, 2] * (thickness / (2 * axial_divisions))
    nodes = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), z])
    return nodes, orient_positively(nodes, elements, "tet10")
