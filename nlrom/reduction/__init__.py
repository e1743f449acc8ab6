"""Craig-Bampton reduction at N mesh positions, MoGeSeC auxiliary nodes, state transfer, ROM file.

``reduced_model`` returns the coupled ROM of a case (cached in ``meshes/<case>/rom_<N>.h5`` by
its inputs), ``build_rom`` builds one; ``coupled_mode_shapes`` and ``contact_view`` expand a
position's modes and contact springs onto both meshes for pictures (docs/reduction.md)."""

from nlrom.reduction.mogesec import select_auxiliary_nodes
from nlrom.reduction.rom import (
    CoupledROM,
    build_rom,
    check_reducible,
    contact_slots,
    coupled_modes,
    load_rom,
    reduced_model,
    rom_path,
    save_rom,
)
from nlrom.reduction.views import contact_view, coupled_mode_shapes, render_contact_view, render_coupled_modes

__all__ = [
    "CoupledROM",
    "build_rom",
    "check_reducible",
    "contact_slots",
    "contact_view",
    "coupled_mode_shapes",
    "coupled_modes",
    "load_rom",
    "reduced_model",
    "render_contact_view",
    "render_coupled_modes",
    "rom_path",
    "save_rom",
    "select_auxiliary_nodes",
]
