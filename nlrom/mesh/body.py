"""Whole-body meshes: the gmsh sector replicated z times (2D tri6) or extruded in layers across
the face and split into quadratic tetrahedra (3D tet10, twisted for helical gears).

Node numbering is by sector: node k of tooth j is ``j * nodes_per_sector + k`` and its
coordinates are those of node k of tooth 0 turned by 2 pi j / z, so the one-tooth advance is
the exact permutation ``k + j n -> k + ((j + 1) mod z) n`` (:attr:`BodyMesh.tooth_permutation`).
Element node order is VTK's (tri6: corners, then mid-edges 01, 12, 20; tet10: corners, then
01, 12, 20, 03, 13, 23), with positive orientation.
"""

from __future__ import annotations

import math

import numpy as np

from nlrom.case import GearSpec, MeshSpec
from nlrom.geometry.gear import GearGeometry
from nlrom.io.mesh import REGIONS, BodyMesh
from nlrom.mesh.sector import SectorMesh, rotate_points


#: groups whose nodes / boundary cells are kept per tooth
def _globalise(ext: np.ndarray, n_own: int, teeth: int) -> np.ndarray:
    """Extended sector indices -> global indices for every tooth: shape (teeth, *ext.shape)."""
    j = np.arange(teeth).reshape((teeth,) + (1,) * ext.ndim)
    own = ext < n_own
    return np.where(own, j * n_own + ext, ((j + 1) % teeth) * n_own + ext - n_own)


def _replicate_nodes(own_nodes: np.ndarray, teeth: int) -> np.ndarray:
    pitch = 2 * math.pi / teeth
    copies = []
    for j in range(teeth):
        turned = own_nodes.copy()
        turned[:, :2] = rotate_points(own_nodes[:, :2], pitch * j)
        copies.append(turned)
    return np.vstack(copies)


def _assemble_body(name, dim, element_type, own_nodes, cells, region, thickness, teeth, curve_nodes, edges):
    n_own = len(own_nodes)
    nodes = _replicate_nodes(own_nodes, teeth)
    elements = _globalise(cells, n_own, teeth).reshape(-1, cells.shape[1])
    count = np.arange(teeth * n_own)
    permutation = (count + n_own) % (teeth * n_own)
    node_groups = {g: _globalise(v, n_own, teeth) for g, v in curve_nodes.items()}
    boundary = {g: _globalise(v, n_own, teeth) for g, v in edges.items()}
    return BodyMesh(
        name=name,
        dim=dim,
        element_type=element_type,
        nodes=nodes,
        elements=elements,
        element_region=np.tile(region, teeth),
        element_thickness=np.tile(thickness, teeth),
        teeth=teeth,
        nodes_per_sector=n_own,
        tooth_permutation=permutation,
        node_groups=node_groups,
        boundary=boundary,
    )


def _tooth_groups(sector: SectorMesh) -> tuple[dict, dict]:
    """Sector curve groups -> the per-tooth groups (both fillets form the root fillet)."""
    curves, edges = sector.curve_nodes, sector.edges
    nodes = {
        "drive_flank": curves["drive_flank"],
        "coast_flank": curves["coast_flank"],
        "root_fillet": np.concatenate([curves["coast_fillet"][::-1], curves["drive_fillet"][1:]]),
        "bore": curves["bore"],
    }
    cells = {
        "drive_flank": edges["drive_flank"],
        "coast_flank": edges["coast_flank"],
        "root_fillet": np.vstack([edges["coast_fillet"], edges["drive_fillet"]]),
        "bore": edges["bore"],
    }
    return nodes, cells


def region_intervals(spec: GearSpec) -> dict[str, tuple[float, float]]:
    """Axial extent (z_lo, z_hi) of each region about mid-face: teeth and rim over the face
    width, the web over its thickness about ``web_offset``, the hub over its width."""
    half = {"hub": spec.hub_width / 2, "web": spec.web_thickness / 2, "rim": spec.face_width / 2}
    centre = {"hub": 0.0, "web": spec.web_offset, "rim": 0.0}
    return {r: (centre[r] - half[r], centre[r] + half[r]) for r in half}


def body_mesh_2d(name: str, sector: SectorMesh, spec: GearSpec, teeth: int) -> BodyMesh:
    """Replicate a sector into the whole 2D plane-stress body."""
    width = {r: hi - lo for r, (lo, hi) in region_intervals(spec).items()}
    by_code = {code: width[r] for r, code in REGIONS.items()}
    thickness = np.array([by_code[c] for c in sector.region])
    nodes, cells = _tooth_groups(sector)
    return _assemble_body(
        name, 2, "tri6", sector.nodes, sector.triangles, sector.region, thickness, teeth, nodes, cells
    )


def axial_levels(intervals, layer_size: float) -> np.ndarray:
    """Corner levels across the face: both faces of every region (z_lo, z_hi) are levels; the
    intervals between are split into layers of at most ``layer_size``."""
    breaks = np.unique(np.round(np.concatenate([list(i) for i in intervals]), 12))
    levels = [breaks[0]]
    for lo, hi in zip(breaks[:-1], breaks[1:]):
        count = max(1, math.ceil((hi - lo) / layer_size - 1e-9))
        levels.extend(np.linspace(lo, hi, count + 1)[1:])
    return np.array(levels)


# the three tetrahedra of a prism whose base corners are sorted A < B < C (slots 0, 1, 2);
# a vertex is (slot, top?) -- every quad face is cut from its smallest corner's bottom node,
# so neighbouring prisms (and neighbouring sectors) agree on the diagonals.
_PRISM_TETS = (((0, 0), (1, 0), (2, 0), (2, 1)), ((0, 0), (1, 0), (1, 1), (2, 1)), ((0, 0), (0, 1), (1, 1), (2, 1)))
_TET_EDGES = ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))
_TRI6_MID = {(0, 1): 3, (1, 2): 4, (0, 2): 5}


def body_mesh_3d(name: str, sector: SectorMesh, spec: GearSpec, mesh: MeshSpec, gear: GearGeometry) -> BodyMesh:
    """Extrude the sector across the face in layers (hub, web and rim each over their own
    width), split each quadratic prism into three tet10, replicate, and twist helical gears by
    w tan(beta) / r about the axis."""
    extents = region_intervals(spec)
    corner_levels = axial_levels(list(extents.values()), mesh.axial_element_size)
    levels = np.empty(2 * len(corner_levels) - 1)
    levels[0::2] = corner_levels
    levels[1::2] = 0.5 * (corner_levels[:-1] + corner_levels[1:])
    n2 = len(sector.nodes)
    n_ext3 = len(levels) * n2

    def index3(ext2, level):  # 3D extended index of (2D extended index, level index)
        return np.where(ext2 < n2, level * n2 + ext2, n_ext3 + level * n2 + ext2 - n2)

    def layers_of(region_name):
        lo, hi = extents[region_name]
        return [
            i
            for i in range(len(corner_levels) - 1)
            if corner_levels[i] >= lo - 1e-12 and corner_levels[i + 1] <= hi + 1e-12
        ]

    tri = sector.triangles
    order = np.argsort(tri[:, :3], axis=1)
    corners = np.take_along_axis(tri[:, :3], order, axis=1)
    mid = np.empty((len(tri), 3, 3), dtype=np.int64)
    for (a, b), m in _TRI6_MID.items():
        mid[:, a, b] = mid[:, b, a] = tri[:, m]
    slot_mid = np.empty_like(mid)  # mid-edge node between sorted slots s, t
    for s in range(3):
        for t in range(3):
            slot_mid[:, s, t] = mid[np.arange(len(tri)), order[:, s], order[:, t]]

    tets, tet_region = [], []
    for region_name, code in REGIONS.items():
        in_region = sector.region == code
        for layer in layers_of(region_name):
            base = 2 * layer
            c, sm = corners[in_region], slot_mid[in_region]
            for tet in _PRISM_TETS:
                vertex = [index3(c[:, s], base + 2 * top) for s, top in tet]
                edge_mid = []
                for p, q in _TET_EDGES:
                    (s1, t1), (s2, t2) = tet[p], tet[q]
                    node2 = c[:, s1] if s1 == s2 else sm[:, s1, s2]
                    level = base + 2 * t1 if t1 == t2 else base + 1
                    edge_mid.append(index3(node2, level))
                tets.append(np.column_stack(vertex + edge_mid))
                tet_region.append(np.full(len(c), code))
    tets, tet_region = np.vstack(tets), np.concatenate(tet_region)

    boundary = {}
    groups_2d, cells_2d = _tooth_groups(sector)
    for group, edges in cells_2d.items():
        region_name = "hub" if group == "bore" else "rim"
        boundary[group] = np.vstack([_extruded_faces(edges, 2 * layer, index3) for layer in layers_of(region_name)])
    node_groups = {}
    for group, ext2 in groups_2d.items():
        region_name = "hub" if group == "bore" else "rim"
        used_levels = sorted(
            {lv for layer in layers_of(region_name) for lv in (2 * layer, 2 * layer + 1, 2 * layer + 2)}
        )
        node_groups[group] = np.concatenate([index3(ext2, lv) for lv in used_levels])

    # compact: keep only the nodes that elements use (hub/web levels leave some unused)
    used_own = np.unique(np.where(tets < n_ext3, tets, tets - n_ext3))
    compact = np.full(n_ext3, -1, dtype=np.int64)
    compact[used_own] = np.arange(len(used_own))
    n_own = len(used_own)

    def recode(ext3):
        own = ext3 < n_ext3
        partner = compact[np.where(own, ext3, ext3 - n_ext3)]
        if np.any(partner < 0):
            raise AssertionError("3D sector boundary references a node no element uses")
        return np.where(own, partner, n_own + partner)

    level_of, node2_of = np.divmod(used_own, n2)
    own_nodes = np.column_stack([sector.nodes[node2_of], levels[level_of]])
    tets = recode(tets)
    tets = _orient_tets(np.vstack([own_nodes, _turn(own_nodes, 2 * math.pi / gear.teeth)]), tets)
    body = _assemble_body(
        name,
        3,
        "tet10",
        own_nodes,
        tets,
        tet_region,
        np.empty(0),
        gear.teeth,
        {g: recode(v) for g, v in node_groups.items()},
        {g: recode(v) for g, v in boundary.items()},
    )
    if gear.helix_angle != 0.0:
        twist = gear.twist_angle(body.nodes[:, 2])
        c, s = np.cos(twist), np.sin(twist)
        x, y = body.nodes[:, 0].copy(), body.nodes[:, 1].copy()
        body.nodes[:, 0] = c * x - s * y
        body.nodes[:, 1] = s * x + c * y
    return BodyMesh(**{**body.__dict__, "element_thickness": np.empty(0)})


def _turn(points3: np.ndarray, angle: float) -> np.ndarray:
    out = points3.copy()
    out[:, :2] = rotate_points(points3[:, :2], angle)
    return out


def _extruded_faces(edges: np.ndarray, base: int, index3) -> np.ndarray:
    """The two triangle6 faces of each line3 edge extruded through one layer, cut by the same
    diagonal rule as the prisms (from the smaller corner's bottom node)."""
    a, b, m = edges[:, 0], edges[:, 2], edges[:, 1]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    b0, h0 = index3(lo, base), index3(hi, base)
    b2, h2 = index3(lo, base + 2), index3(hi, base + 2)
    mid0, mid1, mid2 = index3(m, base), index3(m, base + 1), index3(m, base + 2)
    lo1, hi1 = index3(lo, base + 1), index3(hi, base + 1)
    first = np.column_stack([b0, h0, h2, mid0, hi1, mid1])
    second = np.column_stack([b0, h2, b2, mid1, mid2, lo1])
    return np.vstack([first, second])


def _orient_tets(ext_nodes: np.ndarray, tets: np.ndarray) -> np.ndarray:
    """Swap corners 1 and 2 (and their edges) of tets with negative volume."""
    p = ext_nodes[tets[:, :4]]
    volume = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    flip = volume < 0
    tets[flip] = tets[flip][:, [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]]
    return tets


def element_quality(body: BodyMesh) -> np.ndarray:
    """Shape quality of the corner simplex, 1 for the regular one: triangles
    4 sqrt(3) A / sum(l^2); tetrahedra (mean ratio) 12 (3 V)^(2/3) / sum(l^2)."""
    p = body.nodes[body.elements[:, : body.dim + 1]]
    if body.dim == 2:
        e = [p[:, 1] - p[:, 0], p[:, 2] - p[:, 1], p[:, 0] - p[:, 2]]
        area = 0.5 * (e[0][:, 0] * -e[2][:, 1] + e[0][:, 1] * e[2][:, 0])
        return 4 * math.sqrt(3) * area / sum((v**2).sum(1) for v in e)
    pairs = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
    lengths = sum(((p[:, i] - p[:, j]) ** 2).sum(1) for i, j in pairs)
    volume = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0]) / 6
    return 12 * np.cbrt(3 * volume) ** 2 / lengths * np.sign(volume)
