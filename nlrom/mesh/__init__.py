"""gmsh tooth-and-web meshes of both bodies, cyclic-symmetric, cached by an inputs hash."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

from nlrom.case import Case, content_hash
from nlrom.errors import NlromInputError
from nlrom.geometry.pair import PairGeometry, pair_geometry
from nlrom.io.mesh import FORMAT_VERSION, BodyMesh, check_formats, load_cache, save_cache, write_exchange
from nlrom.mesh.body import body_mesh_2d, body_mesh_3d, element_quality
from nlrom.mesh.estimate import check_memory
from nlrom.mesh.sector import MeshError, mesh_sector

DEFAULT_FORMATS = ("msh", "vtu")


@dataclass(frozen=True)
class MeshReport:
    body: BodyMesh
    files: list[Path]
    seconds: float
    cached: bool
    min_quality: float


def mesh_inputs_hash(case: Case, pair: PairGeometry, name: str, dim: int) -> str:
    """Hash of everything a body mesh depends on: its gear geometry, blank and mesh settings."""
    gear = getattr(pair, name)
    return content_hash(
        {
            "gear": dataclasses.asdict(gear),
            "spec": dataclasses.asdict(case.gears()[name]),
            "mesh": dataclasses.asdict(case.mesh),
            "dim": dim,
            "version": FORMAT_VERSION,
        }
    )


def build_body_mesh(case: Case, pair: PairGeometry, name: str, dim: int, verbose: bool = False) -> BodyMesh:
    """Mesh one body (no cache, no files)."""
    spec, gear = case.gears()[name], getattr(pair, name)
    if dim == 2 and spec.web_offset != 0.0:
        raise NlromInputError(
            f"{case.path}: [{name}] web_offset_mm = {spec.web_offset * 1e3:g}: a 2D (plane) body has no axial "
            "offset; allowed: 0 with [mesh] dim = 2, or [mesh] dim = 3"
        )
    sector = mesh_sector(gear, spec, case.mesh, verbose)
    if dim == 2:
        return body_mesh_2d(name, sector, spec, gear.teeth)
    return body_mesh_3d(name, sector, spec, case.mesh, gear)


def body_meshes(
    case: Case, dim: int | None = None, mesh_dir: Path | str = "meshes", formats=DEFAULT_FORMATS, verbose: bool = False
) -> dict[str, MeshReport]:
    """Meshes of pinion and gear, read from ``mesh_dir/<case>/`` when the inputs are unchanged,
    else built and written there (cache .npz plus the exchange ``formats``)."""
    dim = dim or case.mesh.dim
    check_formats(formats)  # before any file is written
    pair = pair_geometry(case)
    folder_exists = (Path(mesh_dir) / case.name).exists()
    if not folder_exists or not all(
        (Path(mesh_dir) / case.name / f"{b}_{dim}d.npz").exists() for b in ("pinion", "gear")
    ):
        check_memory(case, dim)  # refuse what would exhaust the machine before meshing
    folder = Path(mesh_dir) / case.name
    folder.mkdir(parents=True, exist_ok=True)
    reports = {}
    for name in ("pinion", "gear"):
        start = time.perf_counter()
        stem = folder / f"{name}_{dim}d"
        inputs = mesh_inputs_hash(case, pair, name, dim)
        body = load_cache(stem.with_suffix(".npz"), inputs)
        cached = body is not None and all(stem.with_suffix("." + f).exists() for f in formats)
        if not cached:
            body = build_body_mesh(case, pair, name, dim, verbose)
            save_cache(body, stem.with_suffix(".npz"), inputs)
            write_exchange(body, stem, list(formats))
        quality = element_quality(body)
        if quality.min() <= 0:
            raise MeshError(f"[mesh] the {name} mesh has inverted elements (minimum quality {quality.min():.3g})")
        reports[name] = MeshReport(
            body=body,
            files=[stem.with_suffix("." + f) for f in formats],
            seconds=time.perf_counter() - start,
            cached=cached,
            min_quality=float(quality.min()),
        )
    return reports


__all__ = ["BodyMesh", "MeshError", "MeshReport", "body_meshes", "build_body_mesh", "mesh_inputs_hash"]
