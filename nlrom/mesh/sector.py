"""gmsh mesh of one cyclic sector: one tooth with half a space either side, rim, web and hub.

The sector spans the angles [-pi/z, pi/z] of the gear's local frame (tooth 0 on +x). Its two
radial edges are meshed periodically (gmsh ``setPeriodic`` with the rotation 2 pi / z), so the
nodes of the right edge are the rotated images of the nodes of the left edge; replicating the
sector z times then gives an exactly cyclic-symmetric body (:mod:`nlrom.mesh.body`).

Indexing of the result ("extended" local indices): the sector's own nodes are 0..n-1 (the
left radial edge included, the right one excluded); a node of the right edge is written
n + k, where k is its partner on the left edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gmsh
import numpy as np

from nlrom.case import GearSpec, MeshSpec
from nlrom.errors import NlromInputError
from nlrom.geometry.gear import GearGeometry, tooth_profile
from nlrom.io.mesh import REGIONS

#: region codes of the elements
#: curve groups of one tooth that become node groups / boundary groups
CURVE_GROUPS = ("coast_fillet", "coast_flank", "drive_flank", "drive_fillet", "bore")


class MeshError(NlromInputError):
    """gmsh failed or produced an unusable mesh."""


@dataclass(frozen=True)
class SectorMesh:
    """One 2D tri6 sector in extended local indexing (see module docstring)."""

    nodes: np.ndarray  #: (n, 2) own nodes
    triangles: np.ndarray  #: (ne, 6) extended indices
    region: np.ndarray  #: (ne,) REGIONS code
    edges: dict[str, np.ndarray]  #: group -> (m, 3) line3 edges, extended indices
    curve_nodes: dict[str, np.ndarray]  #: group -> extended node indices ordered along the curve


def _radii(spec: GearSpec, gear: GearGeometry) -> tuple[float, float, float]:
    return spec.bore_diameter / 2, spec.hub_diameter / 2, gear.root_radius - spec.rim_thickness


def mesh_sector(gear: GearGeometry, spec: GearSpec, mesh: MeshSpec, verbose: bool = False) -> SectorMesh:
    """Mesh one sector with gmsh (OCC kernel, quadratic triangles)."""
    profile = tooth_profile(gear, mesh.profile_points)
    r_bore, r_hub, r_rim = _radii(spec, gear)
    half = math.pi / gear.teeth
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 1 if verbose else 0)
        gmsh.model.add("sector")
        occ = gmsh.model.occ
        centre = occ.addPoint(0, 0, 0)

        def polar(r, a):
            return occ.addPoint(r * math.cos(a), r * math.sin(a), 0)

        left = [polar(r, -half) for r in (r_bore, r_hub, r_rim, gear.root_radius)]
        right = [polar(r, half) for r in (r_bore, r_hub, r_rim, gear.root_radius)]
        arcs = [occ.addCircleArc(left[i], centre, right[i]) for i in range(3)]
        left_lines = [occ.addLine(left[i], left[i + 1]) for i in range(3)]
        right_lines = [occ.addLine(right[i], right[i + 1]) for i in range(3)]

        drive = [profile.fillet, profile.flank]
        coast = [c * np.array([1.0, -1.0]) for c in drive]
        meet = profile.root_angle >= half - 1e-12

        construction_points = [centre]  # removed before meshing, else gmsh gives them nodes

        def spline(points, first, last):
            inner = [occ.addPoint(x, y, 0) for x, y in points[1:-1]]
            construction_points.extend(inner)
            return occ.addSpline([first, *inner, last])

        coast_root = left[3] if meet else occ.addPoint(*coast[0][0], 0)
        drive_root = right[3] if meet else occ.addPoint(*drive[0][0], 0)
        coast_form, coast_tip = occ.addPoint(*coast[1][0], 0), occ.addPoint(*coast[1][-1], 0)
        drive_form, drive_tip = occ.addPoint(*drive[1][0], 0), occ.addPoint(*drive[1][-1], 0)
        curves = {
            "coast_fillet": spline(coast[0], coast_root, coast_form),
            "coast_flank": spline(coast[1], coast_form, coast_tip),
            "tip": occ.addCircleArc(coast_tip, centre, drive_tip),
            "drive_flank": spline(drive[1][::-1], drive_tip, drive_form),
            "drive_fillet": spline(drive[0][::-1], drive_form, drive_root),
            "bore": arcs[0],
        }
        outline = [curves[k] for k in ("coast_fillet", "coast_flank", "tip", "drive_flank", "drive_fillet")]
        if not meet:
            outline = [
                occ.addCircleArc(left[3], centre, coast_root),
                *outline,
                occ.addCircleArc(drive_root, centre, right[3]),
            ]
        loops = {
            "hub": [arcs[0], right_lines[0], -arcs[1], -left_lines[0]],
            "web": [arcs[1], right_lines[1], -arcs[2], -left_lines[1]],
            "rim": [arcs[2], right_lines[2], *[-c for c in outline[::-1]], -left_lines[2]],
        }
        surfaces = {name: occ.addPlaneSurface([occ.addCurveLoop(loop)]) for name, loop in loops.items()}
        occ.remove([(0, t) for t in construction_points])
        occ.synchronize()

        c, s = math.cos(2 * half), math.sin(2 * half)
        rotation = [c, -s, 0, 0, s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
        gmsh.model.mesh.setPeriodic(1, right_lines, left_lines, rotation)
        _size_field(curves, mesh, gear)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.HighOrderOptimize", 0)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(2)
        return _collect(surfaces, curves, right_lines, gear.teeth)
    except Exception as err:  # gmsh raises plain Exceptions
        if isinstance(err, MeshError):
            raise
        raise MeshError(f"[mesh] gmsh failed to mesh the {gear.name} sector: {err}") from None
    finally:
        gmsh.finalize()


def _size_field(curves: dict[str, int], mesh: MeshSpec, gear: GearGeometry) -> None:
    """Fine along flanks and fillets, growing to the body size over about one tooth height."""
    field = gmsh.model.mesh.field
    distance = field.add("Distance")
    field.setNumbers(
        distance,
        "CurvesList",
        [curves[k] for k in ("coast_fillet", "coast_flank", "tip", "drive_flank", "drive_fillet")],
    )
    field.setNumber(distance, "Sampling", 200)
    threshold = field.add("Threshold")
    field.setNumber(threshold, "InField", distance)
    field.setNumber(threshold, "SizeMin", mesh.flank_element_size)
    field.setNumber(threshold, "SizeMax", max(mesh.body_element_size, mesh.flank_element_size))
    field.setNumber(threshold, "DistMin", 0.5 * mesh.flank_element_size)
    field.setNumber(threshold, "DistMax", 2.0 * gear.normal_module + mesh.body_element_size)
    field.setAsBackgroundMesh(threshold)
    for option in ("Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature", "Mesh.MeshSizeExtendFromBoundary"):
        gmsh.option.setNumber(option, 0)


def _collect(surfaces: dict[str, int], curves: dict[str, int], right_lines: list[int], teeth: int) -> SectorMesh:
    tags, coords, _ = gmsh.model.mesh.getNodes()
    xy = coords.reshape(-1, 3)[:, :2]
    # right-edge slave node -> its left-edge master
    slave_to_master: dict[int, int] = {}
    for line in right_lines:
        _, slaves, masters, _ = gmsh.model.mesh.getPeriodicNodes(1, line, includeHighOrderNodes=True)
        slave_to_master.update(zip(slaves.tolist(), masters.tolist()))
    own = np.array([t for t in tags.tolist() if t not in slave_to_master])
    index = {t: i for i, t in enumerate(own.tolist())}
    n_own = len(own)
    for slave, master in slave_to_master.items():
        index[slave] = n_own + index[master]
    lookup = np.vectorize(index.__getitem__, otypes=[np.int64])
    position = {t: i for i, t in enumerate(tags.tolist())}
    nodes = xy[[position[t] for t in own.tolist()]]

    triangles, region = [], []
    for name, surface in surfaces.items():
        types, _, node_tags = gmsh.model.mesh.getElements(2, surface)
        if list(types) != [9]:
            raise MeshError(f"[mesh] expected quadratic triangles (gmsh type 9) in the {name}, got {list(types)}")
        tri = lookup(node_tags[0].reshape(-1, 6))
        triangles.append(tri)
        region.append(np.full(len(tri), REGIONS[name]))
    triangles = np.vstack(triangles)
    ext = np.vstack([nodes, rotate_points(nodes, 2 * math.pi / teeth)])
    corners = ext[triangles[:, :3]]
    d1, d2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    signed = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    flip = signed < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1, 5, 4, 3]]

    edges, curve_nodes = {}, {}
    for name in CURVE_GROUPS:
        types, _, node_tags = gmsh.model.mesh.getElements(1, curves[name])
        edges[name] = lookup(node_tags[0].reshape(-1, 3))
        ctags, _, param = gmsh.model.mesh.getNodes(1, curves[name], includeBoundary=True)
        order = np.argsort(_curve_parameter(ctags, param, xy, position))
        curve_nodes[name] = lookup(ctags[order])
    return SectorMesh(
        nodes=nodes, triangles=triangles, region=np.concatenate(region), edges=edges, curve_nodes=curve_nodes
    )


def _curve_parameter(tags, param, xy, position):
    """Order curve nodes by radius for flanks/fillets (monotone) and by angle for the bore."""
    pts = xy[[position[t] for t in tags.tolist()]]
    radius = np.hypot(pts[:, 0], pts[:, 1])
    if np.ptp(radius) < 1e-9 * radius.max():
        return np.arctan2(pts[:, 1], pts[:, 0])
    return radius


def rotate_points(points: np.ndarray, angle: float) -> np.ndarray:
    """Rotate (n, 2) points counter-clockwise by ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    return points @ np.array([[c, s], [-s, c]])
