"""gmsh mesh of one tooth alone, cut at its root chord: the tooth that beam models clamp.

The outline is the rack-generated tooth of :func:`nlrom.geometry.gear.tooth_profile` (both
fillets, both involute flanks, the tip arc) closed by the chord x = x_0 = r_f cos(theta_f)
between the fillets' ends on the root circle. Used as a second, independent FE model of the
tooth part of the compliance breakdown (:mod:`nlrom.contact.breakdown`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gmsh
import numpy as np

from nlrom.geometry.gear import GearGeometry, tooth_profile
from nlrom.mesh.sector import MeshError


@dataclass(frozen=True)
class ToothMesh:
    """tri6 mesh of tooth 0 (local frame, drive flank at +y) with its root chord's nodes."""

    nodes: np.ndarray  #: (n, 2)
    elements: np.ndarray  #: (ne, 6), VTK order, counter-clockwise
    drive_flank: np.ndarray  #: node indices on the drive flank, from the form circle to the tip
    root_chord: np.ndarray  #: node indices on the chord x = x_0
    root_chord_x: float
    element_type: str = "tri6"


def mesh_tooth(gear: GearGeometry, element_size: float, points_per_curve: int = 60) -> ToothMesh:
    """Mesh tooth 0 down to its root chord with quadratic triangles of size ``element_size``."""
    profile = tooth_profile(gear, points_per_curve)
    fillet, flank = profile.fillet, profile.flank
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("tooth")
        occ = gmsh.model.occ
        drive = [occ.addPoint(x, y, 0) for x, y in np.vstack([fillet, flank[1:]])]
        coast = [occ.addPoint(x, -y, 0) for x, y in np.vstack([fillet, flank[1:]])]
        centre = occ.addPoint(0, 0, 0)
        k = len(fillet) - 1
        curves = {
            "chord": occ.addLine(coast[0], drive[0]),
            "drive_fillet": occ.addSpline(drive[: k + 1]),
            "drive_flank": occ.addSpline(drive[k:]),
            "tip": occ.addCircleArc(drive[-1], centre, coast[-1]),
            "coast_flank": occ.addSpline(coast[k:][::-1]),
            "coast_fillet": occ.addSpline(coast[: k + 1][::-1]),
        }
        occ.addPlaneSurface([occ.addCurveLoop(list(curves.values()))])
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", element_size)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        types, _, element_nodes = gmsh.model.mesh.getElements(2)
        if list(types) != [9]:
            raise MeshError(f"[mesh] expected quadratic triangles in the tooth mesh, got {list(types)}")
        position = np.zeros(int(tags.max()) + 1, dtype=np.int64)
        position[tags] = np.arange(len(tags))
        elements = position[element_nodes[0].reshape(-1, 6).astype(np.int64)]

        def curve_nodes(name):
            ctags, _, _ = gmsh.model.mesh.getNodes(1, curves[name], includeBoundary=True)
            return position[ctags.astype(np.int64)]

        drive_flank, chord = curve_nodes("drive_flank"), curve_nodes("chord")
    except Exception as err:  # gmsh raises plain Exceptions
        raise MeshError(f"[mesh] gmsh failed to mesh the {gear.name} tooth alone: {err}") from None
    finally:
        gmsh.finalize()
    xy = coords.reshape(-1, 3)[:, :2]
    used = np.unique(elements)  # the spline points are geometry, not mesh nodes
    index = np.full(len(xy), -1)
    index[used] = np.arange(len(used))
    nodes, elements = xy[used], index[elements]
    corners = nodes[elements[:, :3]]
    d1, d2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    flip = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] < 0
    elements[flip] = elements[flip][:, [0, 2, 1, 5, 4, 3]]
    drive_flank = index[drive_flank]
    drive_flank = drive_flank[np.argsort(np.hypot(*nodes[drive_flank].T))]
    return ToothMesh(
        nodes=nodes,
        elements=elements,
        drive_flank=drive_flank,
        root_chord=index[chord],
        root_chord_x=gear.root_radius * math.cos(profile.root_angle),
    )
