"""Mesh files: the body mesh (:class:`BodyMesh`), its cache (.npz, no pickle; version
:data:`FORMAT_VERSION`, a cache of another version or other inputs is rebuilt, never used) and
the exchange formats written by meshio (.msh with physical groups, .vtu, and on request any
format meshio writes: .inp, .bdf, ...).

Every file is written under a temporary name and renamed, so an interrupted run leaves no
partial mesh behind.
"""

from __future__ import annotations

import logging
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import meshio
import numpy as np

from nlrom.errors import NlromInputError
from nlrom.io.atomic import atomic_path

FORMAT_VERSION = 2  # bump whenever the mesher changes what it produces
REGIONS = {"hub": 0, "web": 1, "rim": 2}  #: element region codes (``BodyMesh.element_region``)
TOOTH_GROUPS = ("drive_flank", "coast_flank", "root_fillet", "bore")


@dataclass(frozen=True)
class BodyMesh:
    """FE mesh of one gear body (SI)."""

    name: str
    dim: int
    element_type: str  #: "tri6" or "tet10"
    nodes: np.ndarray  #: (n, dim)
    elements: np.ndarray  #: (ne, 6 | 10)
    element_region: np.ndarray  #: (ne,) code of :data:`REGIONS`
    element_thickness: np.ndarray  #: (ne,) plane-stress thickness in 2D; empty in 3D
    teeth: int
    nodes_per_sector: int
    tooth_permutation: np.ndarray  #: (n,) node of tooth j -> same node of tooth j + 1
    node_groups: dict[str, np.ndarray] = field(default_factory=dict)  #: group -> (teeth, k) nodes
    boundary: dict[str, np.ndarray] = field(default_factory=dict)  #: group -> (teeth, m, 3 | 6) cells

    @property
    def boundary_type(self) -> str:
        return "line3" if self.dim == 2 else "triangle6"


_MESHIO_CELL = {"tri6": "triangle6", "tet10": "tetra10", "line3": "line3", "triangle6": "triangle6"}


def save_cache(body: BodyMesh, path: Path, inputs_hash: str) -> None:
    arrays = {f"group_{g}": v for g, v in body.node_groups.items()}
    arrays |= {f"boundary_{g}": v for g, v in body.boundary.items()}

    def write(tmp):
        with open(tmp, "wb") as fh:
            np.savez(
                fh,
                nodes=body.nodes,
                elements=body.elements,
                element_region=body.element_region,
                element_thickness=body.element_thickness,
                tooth_permutation=body.tooth_permutation,
                meta=np.array([FORMAT_VERSION, body.dim, body.teeth, body.nodes_per_sector]),
                inputs_hash=np.array(inputs_hash),
                name=np.array(body.name),
                element_type=np.array(body.element_type),
                **arrays,
            )

    with atomic_path(path) as tmp:
        write(tmp)


def load_cache(path: Path, inputs_hash: str) -> BodyMesh | None:
    """The cached mesh if the file is readable, current and made from the same inputs (a
    damaged file, which the zip members' CRC-32 reveals, is reported and rebuilt)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            version, dim, teeth, per_sector = (int(v) for v in data["meta"])
            if version != FORMAT_VERSION or str(data["inputs_hash"]) != inputs_hash:
                return None
            return BodyMesh(
                name=str(data["name"]),
                dim=dim,
                element_type=str(data["element_type"]),
                nodes=data["nodes"],
                elements=data["elements"],
                element_region=data["element_region"],
                element_thickness=data["element_thickness"],
                teeth=teeth,
                nodes_per_sector=per_sector,
                tooth_permutation=data["tooth_permutation"],
                node_groups={g: data[f"group_{g}"] for g in TOOTH_GROUPS},
                boundary={g: data[f"boundary_{g}"] for g in TOOTH_GROUPS},
            )
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as err:  # zip CRC-32 checks the data
        if Path(path).exists():
            logging.getLogger("nlrom").warning(
                "%s: cached mesh unreadable or damaged (%s): rebuilding it", path, type(err).__name__
            )
        return None


def to_meshio(body: BodyMesh) -> meshio.Mesh:
    """meshio mesh with one cell block per region and per tooth boundary group; gmsh physical
    groups named ``hub``, ``web``, ``rim``, ``bore`` and ``tooth<j>_<group>``."""
    points = body.nodes if body.dim == 3 else np.column_stack([body.nodes, np.zeros(len(body.nodes))])
    cells, physical, field_data = [], [], {}
    for name, code in REGIONS.items():
        block = body.elements[body.element_region == code]
        if len(block):
            field_data[name] = np.array([code + 1, body.dim])
            cells.append((_MESHIO_CELL[body.element_type], block))
            physical.append(np.full(len(block), code + 1))
    tag = len(REGIONS) + 1
    for group in TOOTH_GROUPS:
        per_tooth = body.boundary[group]
        names = ["bore"] if group == "bore" else [f"tooth{j:03d}_{group}" for j in range(body.teeth)]
        blocks = [per_tooth.reshape(-1, per_tooth.shape[-1])] if group == "bore" else list(per_tooth)
        for name, block in zip(names, blocks):
            field_data[name] = np.array([tag, body.dim - 1])
            cells.append((_MESHIO_CELL[body.boundary_type], block))
            physical.append(np.full(len(block), tag))
            tag += 1
    region = [np.full(len(b), -1) for _, b in cells]
    for k, (_, block) in enumerate(cells[: len(REGIONS)]):
        region[k] = np.full(len(block), k)
    return meshio.Mesh(
        points,
        cells,
        cell_data={"gmsh:physical": physical, "gmsh:geometrical": physical, "region": region},
        field_data=field_data,
    )


def check_formats(formats) -> None:
    """Refuse, before any file is written, an extension meshio cannot write."""
    known = set(meshio.extension_to_filetypes) | {".msh"}
    bad = [ext for ext in formats if "." + str(ext).lstrip(".") not in known]
    if bad:
        raise NlromInputError(
            f"--format {', '.join(bad)}: not a mesh format meshio writes; allowed: "
            f"{', '.join(sorted(e.lstrip('.') for e in known))}"
        )


def write_exchange(body: BodyMesh, stem: Path, formats: list[str]) -> list[Path]:
    """Write ``stem.<ext>`` for each format (``msh`` is gmsh 2.2 with physical groups)."""
    check_formats(formats)
    mesh = to_meshio(body)
    written = []
    for ext in formats:
        path = stem.with_suffix("." + ext)
        file_format = {"msh": "gmsh22"}.get(ext) or meshio._helpers._filetypes_from_path(path)[0]
        if ext == "vtu":  # VTK files take the volume (or area) cells only
            volume = meshio.Mesh(
                mesh.points,
                [
                    mesh.cells[i]
                    for i in range(len(REGIONS))
                    if i < len(mesh.cells) and mesh.cells[i].type == _MESHIO_CELL[body.element_type]
                ],
            )
            with atomic_path(path) as tmp:
                meshio.write(tmp, volume, file_format="vtu")
        else:
            with atomic_path(path) as tmp:
                meshio.write(tmp, mesh, file_format=file_format)
        written.append(path)
    return written
