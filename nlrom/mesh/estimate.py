"""Size of a body's mesh and of the FE work on it, estimated from the case before meshing.

Quadratic triangles of size h cover an area A with about A / (0.433 h^2) elements and twice
as many nodes; the toothed rim (the tooth sectors down to one tooth height below the root) is
meshed at the flank size, the rest at the body size; 3D multiplies the nodes by the 2
(2 layers + 1) levels of the extrusion (which overestimates 3D by about 2x). Memory: the mesh
and the sparse stiffness and mass, about 1 kB per DoF in 2D (26 non-zeros a row, K and M) and
4 kB in 3D (80 a row); a direct factorisation needs more on top (3D: Pardiso about 20 kB per
DoF, docs/validation.md). The estimate is an order of magnitude, to refuse what would exhaust
the machine before meshing, not a forecast.
"""

from __future__ import annotations

import math
import os

from nlrom.case import Case, NlromInputError

BYTES_PER_DOF = {2: 1.0e3, 3: 4.0e3}
MEMORY_SHARE = 0.8  #: default limit: this share of the machine's memory


def machine_memory_GiB() -> float:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        return 16.0


def estimate(case: Case, dim: int) -> dict:
    """Nodes, DoFs and memory (GiB) of both bodies' meshes and FE models (module docstring)."""
    from nlrom.geometry.gear import profile_area, tooth_profile
    from nlrom.geometry.pair import pair_geometry

    pair = pair_geometry(case)
    mesh = case.mesh
    out = {"nodes": 0, "dofs": 0}
    for name in ("pinion", "gear"):
        gear, spec = getattr(pair, name), case.gears()[name]
        tooth_height = gear.tip_radius - gear.root_radius
        fine_inner = max(gear.root_radius - tooth_height, spec.bore_diameter / 2)
        fine = gear.teeth * profile_area(gear, tooth_profile(gear, 24), fine_inner)
        coarse = math.pi * (fine_inner**2 - (spec.bore_diameter / 2) ** 2)
        nodes = 2 * (fine / (0.433 * mesh.flank_element_size**2) + coarse / (0.433 * mesh.body_element_size**2))
        if dim == 3:
            nodes *= 2 * max(1, math.ceil(spec.face_width / mesh.axial_element_size)) + 1
        out["nodes"] += int(nodes)
        out["dofs"] += int(nodes * dim)
    out["memory_GiB"] = out["dofs"] * BYTES_PER_DOF[dim] / 2**30
    return out


def check_memory(case: Case, dim: int, limit_GiB: float | None = None) -> dict:
    """The estimate, or NlromInputError with it and the keys to change when it exceeds
    ``limit_GiB`` (default ``MEMORY_SHARE`` of the machine's memory; env NLROM_MAX_MEMORY_GIB)."""
    limit = limit_GiB or float(os.environ.get("NLROM_MAX_MEMORY_GIB", 0) or MEMORY_SHARE * machine_memory_GiB())
    size = estimate(case, dim)
    if size["memory_GiB"] > limit:
        raise NlromInputError(
            f"{case.path}: the {dim}D meshes would have about {size['nodes']:,} nodes ({size['dofs']:,} DoFs) and need "
            f"about {size['memory_GiB']:.1f} GiB, above the limit of {limit:.1f} GiB (--max-memory-GiB); allowed: "
            "larger [mesh] flank_element_size_mm / body_element_size_mm"
            + (" / axial_element_size_mm" if dim == 3 else "")
            + ", or fewer teeth"
        )
    return size
