"""The ROM file (HDF5): the typed objects (:class:`CoupledROM` of two :class:`BodyROM`), their
datasets and attributes (:data:`BODY_ARRAYS`, :data:`ROM_ARRAYS`, :data:`ROM_SCALARS`), the
version :data:`ROM_FORMAT_VERSION`, the writer :func:`save_rom` and the readers.

A ROM is derived data, rebuilt from its case: :func:`read_rom` refuses a file of another format
version (:class:`nlrom.errors.NlromInputError`, exit 2 at the CLI: "rebuild it with nlrom
reduce"), a damaged one (every dataset carries a Fletcher-32 checksum) or one that is no ROM;
:func:`load_rom`, the cache's reader (``meshes/<case>/rom_<N>.h5``), returns None where
:func:`read_rom` refuses or the inputs differ, so that the ROM is rebuilt, never silently used.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from nlrom.errors import NlromInputError
from nlrom.io.atomic import atomic_path
from nlrom.provenance import build_environment_json

ROM_FORMAT_VERSION = 7  #: 6: 3D ROMs (face groups: slot_axial, group_widths, dim); 7: the tilt rule


@dataclass
class BodyROM:
    """Reduced matrices of one body at every position (padded to ``size``)."""

    name: str
    stiffness: np.ndarray  #: (N, r, r)
    mass: np.ndarray  #: (N, r, r)
    transfer: (
        np.ndarray
    )  #: (N, r, r) velocities z -> z + 1 (M-orthogonal projection); the last one -> position 0, re-indexed
    transfer_displacement: np.ndarray  #: (N, r, r) displacements z -> z + 1 (K + mu M norm)
    dofs: np.ndarray  #: (N,) true size at each position
    interface: np.ndarray  #: (N, 2, S) reduced index of each contact slot, -1 if empty
    rigid_interface: np.ndarray  #: (N, 2, S) slot displacement of a unit rotation (-r_b)
    rigid_coordinates: np.ndarray  #: (N, r) reduced coordinates of a unit rigid rotation
    auxiliary_nodes: np.ndarray
    mode_frequencies_Hz: np.ndarray  #: interior (hub-fixed) modes kept
    full_frequencies_Hz: np.ndarray  #: free-rotation full FE, rigid + ACCURACY_MODES
    frequency_error_pct: np.ndarray  #: (N, ACCURACY_MODES)
    mac: np.ndarray  #: (N, ACCURACY_MODES)
    tooth_shift: int

    @property
    def size(self) -> int:
        return self.stiffness.shape[1]

    def polar_inertia(self, position: int = 0) -> float:
        """r^T M r: the body's rigid polar inertia (kg m^2) in its reduced coordinates."""
        r = self.rigid_coordinates[position]
        return float(r @ self.mass[position] @ r)


@dataclass
class CoupledROM:
    case_name: str
    inputs_hash: str
    positions: np.ndarray  #: (N,)
    torques: np.ndarray  #: (L,) of the stiffness table
    pinion: BodyROM
    gear: BodyROM
    slot_roll: np.ndarray  #: (N, 2, S) pinion roll distance xi of each slot (nan: empty)
    slot_reduced_radius: np.ndarray  #: (N, 2, S) R* = rho1 rho2 / (rho1 + rho2)
    slot_load: np.ndarray  #: (L, N, 2, S) static LTCA load of each slot (drive and coast LTCA)
    contact_stiffness: np.ndarray  #: (L, N, 2, S) tangent of the local law at that load
    ste: np.ndarray  #: (L, N, 2) LTCA STE, drive and coast
    strip_half_width: float
    face_width: float
    youngs_modulus: float
    poisson_ratio: float
    backlash_line_of_action: float
    base_radius_pinion: float
    base_radius_gear: float
    coupled_modes_Hz: np.ndarray
    build_s: float
    full_fe_dofs: float = 0.0  #: FE DoFs of both bodies before reduction
    dim: int = 2  #: 2: plane stress bodies; 3: tet10 bodies
    slot_axial: np.ndarray | None = None  #: (N, 2, S) axial centre of each slot's face group (2D: 0)
    group_widths: np.ndarray | None = None  #: (G,) face width of each of the G masters per contact line
    masters_ste_error_pct: float = 0.0  #: 3D: STE of the G-group LTCA against all face strips (the rule's figure)
    masters_tilt_error_pct: float = 0.0  #: 3D: its mesh tilt stiffness against all face strips (the rule's figure)

    @property
    def coupled_dofs(self) -> int:
        return self.pinion.size + self.gear.size

    @property
    def masters_per_line(self) -> int:
        """G contact masters per contact line: slot s of a flank is pair s // G, face group s % G."""
        return len(self.group_widths)

    @property
    def slot_widths(self) -> np.ndarray:
        """(S,) face width each slot of a flank carries."""
        return np.tile(self.group_widths, self.slot_roll.shape[2] // self.masters_per_line)

    def accuracy(self) -> dict:
        return {
            b.name: {"max_freq_error_pct": float(np.abs(b.frequency_error_pct).max()), "min_mac": float(b.mac.min())}
            for b in (self.pinion, self.gear)
        }

    def summary(self) -> dict:
        return {
            "positions": int(len(self.positions)),
            "dofs": {"pinion": self.pinion.size, "gear": self.gear.size, "coupled": self.coupled_dofs},
            "build_s": self.build_s,
            "accuracy": self.accuracy(),
            "coupled_modes_Hz": [float(f) for f in self.coupled_modes_Hz],
            "interior_modes": {b.name: int(len(b.mode_frequencies_Hz)) for b in (self.pinion, self.gear)},
            "auxiliary_nodes": {b.name: int(len(b.auxiliary_nodes)) for b in (self.pinion, self.gear)},
            "full_fe_frequencies_Hz": {
                b.name: [float(f) for f in b.full_frequencies_Hz[1:]] for b in (self.pinion, self.gear)
            },
            "torques_Nm": [float(t) for t in self.torques],
            "dim": int(self.dim),
            "full_fe_dofs": int(self.full_fe_dofs),
            "contact_masters_per_line": self.masters_per_line,
            "contact_masters_ste_error_pct": float(self.masters_ste_error_pct),
            "contact_masters_tilt_error_pct": float(self.masters_tilt_error_pct),
        }


BODY_ARRAYS = (
    "stiffness",
    "mass",
    "transfer",
    "transfer_displacement",
    "dofs",
    "interface",
    "rigid_interface",
    "rigid_coordinates",
    "auxiliary_nodes",
    "mode_frequencies_Hz",
    "full_frequencies_Hz",
    "frequency_error_pct",
    "mac",
)
ROM_ARRAYS = (
    "positions",
    "slot_axial",
    "group_widths",
    "torques",
    "slot_roll",
    "slot_reduced_radius",
    "slot_load",
    "contact_stiffness",
    "ste",
    "coupled_modes_Hz",
)
ROM_SCALARS = (
    "strip_half_width",
    "face_width",
    "youngs_modulus",
    "poisson_ratio",
    "backlash_line_of_action",
    "base_radius_pinion",
    "base_radius_gear",
    "build_s",
    "full_fe_dofs",
    "masters_ste_error_pct",
    "masters_tilt_error_pct",
)


def save_rom(rom: CoupledROM, path: Path | str) -> Path:
    """Write the ROM to HDF5 (``path.partial`` renamed on success)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs.update(
            format_version=ROM_FORMAT_VERSION, inputs_hash=rom.inputs_hash, case_name=rom.case_name, dim=rom.dim
        )
        f.attrs["built_with"] = build_environment_json()  # versions, BLAS kernel and threads, CPU
        for key in ROM_ARRAYS:  # Fletcher-32 checksums, checked when the ROM is read back
            f.create_dataset(key, data=getattr(rom, key), fletcher32=True)
        for key in ROM_SCALARS:
            f.attrs[key] = getattr(rom, key)
        for body in (rom.pinion, rom.gear):
            group = f.create_group(body.name)
            group.attrs["tooth_shift"] = body.tooth_shift
            for key in BODY_ARRAYS:
                group.create_dataset(key, data=getattr(body, key), fletcher32=True)
    return path


def read_rom(path: Path | str) -> CoupledROM:
    """The ROM in ``path``; :class:`NlromInputError` naming the file when it is unreadable,
    damaged (a dataset's checksum), no nlrom ROM or of another format version than
    :data:`ROM_FORMAT_VERSION` (a ROM is rebuilt from its case, not migrated)."""
    try:
        with h5py.File(path, "r") as f:
            version = f.attrs.get("format_version")
            if "inputs_hash" not in f.attrs or "pinion" not in f:
                raise NlromInputError(f"{path}: not an nlrom ROM file")
            if version != ROM_FORMAT_VERSION:
                raise NlromInputError(
                    f"{path}: ROM format {version}; this nlrom reads ROM format {ROM_FORMAT_VERSION} only: "
                    "rebuild it from its case (nlrom reduce)"
                )
            bodies = {
                name: BodyROM(
                    name=name,
                    tooth_shift=int(f[name].attrs["tooth_shift"]),
                    **{k: f[name][k][()] for k in BODY_ARRAYS},
                )
                for name in ("pinion", "gear")
            }
            return CoupledROM(
                case_name=str(f.attrs["case_name"]),
                inputs_hash=str(f.attrs["inputs_hash"]),
                dim=int(f.attrs["dim"]),
                pinion=bodies["pinion"],
                gear=bodies["gear"],
                **{k: f[k][()] for k in ROM_ARRAYS},
                **{k: float(f.attrs[k]) for k in ROM_SCALARS},
            )
    except NlromInputError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as err:
        what = (
            "a dataset's checksum failed (the file is damaged)" if "filter" in str(err).lower() else type(err).__name__
        )
        raise NlromInputError(f"{path}: cannot read the ROM file: {what}") from None


def load_rom(path: Path | str, inputs_hash: str | None = None) -> CoupledROM | None:
    """The cached ROM in ``path`` (:func:`read_rom`), or None when it is missing, refused by
    :func:`read_rom` (reported) or built from other inputs: the caller rebuilds it."""
    if not Path(path).exists():
        return None
    try:
        with h5py.File(path, "r") as f:
            if inputs_hash is not None and f.attrs.get("inputs_hash") != inputs_hash:
                return None
    except OSError:
        pass  # read_rom names what is wrong
    try:
        return read_rom(path)
    except NlromInputError as err:
        logging.getLogger("nlrom").warning("%s: rebuilding it", err)
        return None
