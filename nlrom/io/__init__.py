"""Every file nlrom writes, one module per format, each with its layout (datasets, attributes,
version), its writer and its reader, which returns a typed object and migrates or refuses older
versions in that one place (docs/files.md):

* mesh cache (.npz) and exchange files (.msh, .vtu): :mod:`nlrom.io.mesh`, ``load_cache`` ->
  :class:`BodyMesh`;
* ROM (``rom_<N>.h5``): :mod:`nlrom.io.rom`, ``read_rom`` / ``load_rom`` -> :class:`CoupledROM`;
* run result (``nlrom run``): :mod:`nlrom.io.result`, ``open_result`` -> :class:`RunResult`
  (``.to_xarray()``);
* sweep catalogue: :mod:`nlrom.io.catalogue`, ``read_catalogue`` -> :class:`Catalogue` (rows, attributes);
* lumped sweep point: :mod:`nlrom.io.lumped`, ``open_lumped_result`` -> :class:`LumpedResult`.

:mod:`nlrom.io.integrity` checks any of the HDF5 files (``nlrom verify``). The package imports
no other part of nlrom but the case and the errors: every layer may use it.
"""

from nlrom import lazy_exports

_PUBLIC = {
    "BodyMesh": "nlrom.io.mesh",
    "BodyROM": "nlrom.io.rom",
    "CoupledROM": "nlrom.io.rom",
    "read_rom": "nlrom.io.rom",
    "load_rom": "nlrom.io.rom",
    "save_rom": "nlrom.io.rom",
    "RunResult": "nlrom.io.result",
    "open_result": "nlrom.io.result",
    "Catalogue": "nlrom.io.catalogue",
    "read_catalogue": "nlrom.io.catalogue",
    "LumpedResult": "nlrom.io.lumped",
    "open_lumped_result": "nlrom.io.lumped",
    "verify": "nlrom.io.integrity",
}
__all__ = sorted(_PUBLIC)
__getattr__ = lazy_exports(__name__, _PUBLIC)
