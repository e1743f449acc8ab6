"""nlrom: nonlinear dynamics of gear pairs.

Public API (imported on first use, so ``import nlrom`` stays light)::

    case = nlrom.load_case("cases/hcr_spur.toml")
    pair = nlrom.pair_geometry(case)
    meshes = nlrom.body_meshes(case, dim=2)          # cached in meshes/<case>/
    modes = nlrom.body_modes(case, "gear", count=10)

    from nlrom.lumped.runup import run_up             # a lumped run-up, docs/lumped.md
    runup = run_up(case)

Whole scripts of the Python API (geometry to ROM to a run, a lumped run-up, a sweep) are in
docs/examples/; the test suite runs them.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_PUBLIC = {
    "load_case": "nlrom.case",
    "parse_case": "nlrom.case",
    "Case": "nlrom.case",
    "NlromInputError": "nlrom.case",
    "CaseError": "nlrom.case",
    "pair_geometry": "nlrom.geometry",
    "geometry_summary": "nlrom.geometry",
    "PairGeometry": "nlrom.geometry",
    "GearGeometry": "nlrom.geometry",
    "GeometryError": "nlrom.geometry",
    "tooth_profile": "nlrom.geometry",
    "body_meshes": "nlrom.mesh",
    "build_body_mesh": "nlrom.mesh",
    "BodyMesh": "nlrom.mesh",
    "body_model": "nlrom.fe.body_model",
    "body_modes": "nlrom.fe.body_model",
    "render_body_modes": "nlrom.fe.body_model",
}
__all__ = sorted(_PUBLIC) + ["lumped"]


def lazy_exports(package: str, public: dict[str, str]):
    """The module ``__getattr__`` (PEP 562) of a package whose public names (name -> module)
    are imported on first use, so that importing one of its modules stays light."""

    def __getattr__(name: str):
        if name in public:
            return getattr(importlib.import_module(public[name]), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__


def __getattr__(name: str):
    if name == "lumped":
        return importlib.import_module("nlrom.lumped")
    return _exports(name)


_exports = lazy_exports("nlrom", _PUBLIC)
