"""The NL-ROM run result (HDF5, ``nlrom run``): its layout, its writer and its reader.

Layout of format :data:`RESULT_FORMAT_VERSION` (docs/files.md):

* one row per record (every ``record_stride`` steps): :data:`RECORD_DATASETS` and, per contact
  slot, :data:`SLOT_DATASETS`;
* one row per located impact: :data:`IMPACT_DATASETS`; one row per pinion revolution:
  :data:`CHUNK_DATASETS`;
* the stepper's state at the last checkpoint, ``checkpoint/{u,v,a,active,engaged}``, from which
  ``--resume`` continues;
* fixed datasets: ``case_toml``, ``revolution_substeps``, the manoeuvre's tables, the slots' roll
  distances ``slot_roll_m`` and static loads ``slot_static_load_N`` (position, slot);
* attributes: the run's inputs hashes (guarded by ``inputs_checksum``), its settings, progress
  (``steps_done``, ``status``, ``wall_s``) and totals.

Every dataset carries a Fletcher-32 checksum. The writer (:func:`create_result`,
:func:`append_rows`, :func:`write_checkpoint`, :func:`open_partial`) is driven by
:func:`nlrom.dynamics.run.simulate`; the reader :func:`open_result` returns a :class:`RunResult`,
which reads every format from :data:`OLDEST_READABLE` on (the differences are migrated in
:meth:`RunResult.read`, the one place that knows them) and refuses older or newer ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from nlrom.errors import NlromInputError
from nlrom.io.integrity import check_datasets

#: 4: one row per pinion revolution (``chunk_end_record``: records at each revolution's end);
#: 5: the per-revolution substeps, the manoeuvre's tables and the case text are datasets (they
#: were attributes, which HDF5 stops at 64 KB: about 8,190 revolutions), inputs_checksum;
#: 6: the slots' roll distances and static loads (tooth loads against roll), the settling of a
#: constant-speed run
RESULT_FORMAT_VERSION = 6
OLDEST_READABLE = 3  #: the oldest format :func:`open_result` migrates (tests/data/README_run_formats.md)

RECORD_DATASETS = (  #: (name, dtype, unit) of the per-record datasets
    ("time_s", "f8", "s"),
    ("pinion_angle_rad", "f8", "rad"),
    ("speed_rpm", "f8", "rpm"),
    ("dte_m", "f8", "m"),
    ("ste_m", "f8", "m"),
    ("position", "i4", "1"),
    ("impacts", "i2", "1"),
)
SLOT_DATASETS = (("contact_force_N", "f4", "N"), ("contact_closed", "i1", "1"))  #: per record and slot
IMPACT_DATASETS = (  #: (name, dtype, unit) of the impact log
    ("impact_time_s", "f8", "s"),
    ("impact_slot", "i2", "1"),
    ("impact_approach_m_s", "f8", "m/s"),
    ("impact_rebound_m_s", "f8", "m/s"),
)
CHUNK_DATASETS = (  #: one row per pinion revolution: steps and records at its end, its contact-loss steps
    ("chunk_end_step", "i8", "1"),
    ("chunk_end_record", "i8", "1"),
    ("chunk_loss_steps", "i8", "1"),
)
CHECKPOINT = ("u", "v", "a", "active", "engaged")
#: attributes every readable result holds
REQUIRED_ATTRS = ("torque_Nm", "gear_teeth", "contact_loss_steps", "wall_s", "status", "positions")


# ----------------------------------------------------------------------------- writer


def write_fixed(f: h5py.File, name: str, values) -> None:
    """A dataset of ``values`` (any length: a list that grows with the run or the manoeuvre is
    a dataset, never an attribute, which HDF5 stops at 64 KB) with its Fletcher-32 checksum."""
    values = np.asarray(values)
    f.create_dataset(name, data=values, chunks=(min(len(values), 65536),) + values.shape[1:], fletcher32=True)


def create_result(path: Path, attrs: dict, fixed: dict, slots: int, modal_size: int, records: int) -> h5py.File:
    """A new partial result ``path`` with ``attrs``, the ``fixed`` datasets and the empty
    growing ones of :data:`RESULT_FORMAT_VERSION`, open for writing (a previous partial there is
    removed first, never truncated: a process that still had it open keeps its own copy).
    ``records``: the rows expected (the chunk size), ``modal_size``: the checkpoint's length."""
    path.unlink(missing_ok=True)
    f = h5py.File(path, "x")
    f.attrs.update(attrs)
    f.attrs["format_version"] = RESULT_FORMAT_VERSION
    for name, values in fixed.items():
        write_fixed(f, name, values)
    chunk = (min(max(records, 1), 65536),)
    for name, dtype, _ in RECORD_DATASETS:
        f.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=chunk, fletcher32=True)
    for name, dtype, _ in SLOT_DATASETS:
        f.create_dataset(
            name, shape=(0, slots), maxshape=(None, slots), dtype=dtype, chunks=chunk + (slots,), fletcher32=True
        )
    for name in ("u", "v", "a"):
        f.create_dataset(f"checkpoint/{name}", shape=(modal_size,), dtype="f8", fletcher32=True)
    for name in ("active", "engaged"):
        f.create_dataset(f"checkpoint/{name}", shape=(slots,), dtype="i1", fletcher32=True)
    for name, dtype, _ in IMPACT_DATASETS + CHUNK_DATASETS:
        f.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(4096,), fletcher32=True)
    f.attrs.update(contact_loss_steps=0, spring_law_unconverged_steps=0, impacts_logged=0)
    return f


def append_rows(f: h5py.File, data: dict) -> None:
    """Append the rows ``data`` (dataset name -> values) to the growing datasets."""
    for name, values in data.items():
        ds = f[name]
        start = ds.shape[0]
        ds.resize(start + len(values), axis=0)
        ds[start:] = values


def write_checkpoint(f: h5py.File, state, done: int) -> None:
    """The stepper's state (u, v, a, active, engaged) after ``done`` steps, from which ``--resume``
    continues, and the impact-log rows that belong to those steps."""
    for name, values in zip(CHECKPOINT, state):
        f[f"checkpoint/{name}"][...] = values
    f.attrs["steps_done"] = done
    f.attrs["impacts_logged"] = f["impact_time_s"].shape[0]


def _refusal(f: h5py.File, partial: Path, inputs: dict) -> NlromInputError | None:
    """Why the open partial ``f`` cannot be resumed by a run of ``inputs``: another result
    format, other inputs, a run that ended, or a damaged dataset
    (:func:`nlrom.io.integrity.check_datasets`); None when it can."""
    different = [k for k, v in inputs.items() if f.attrs.get(k) != v]
    if "format_version" in different:
        return NlromInputError(
            f"--resume {partial}: written in result format {f.attrs.get('format_version')}, this nlrom "
            f"continues format {RESULT_FORMAT_VERSION} only; use --force to start again"
        )
    if different:
        return NlromInputError(
            f"--resume {partial}: made with another {', '.join(different)} than this run; "
            "allowed: resume the same case, torque, manoeuvre, ROM and [dynamics] settings, "
            "or --force to start again"
        )
    if f.attrs.get("status") != "running":
        return NlromInputError(
            f"--resume {partial}: its run {f.attrs.get('status')}; resuming would repeat it: change the case "
            "([dynamics] steps_per_period, mesh_damping_ratio, resolved_frequency_Hz) and run with "
            "--force"
        )
    try:
        check_datasets(f)
    except NlromInputError as err:
        return NlromInputError(f"--resume: {err}; use --force to start again")
    return None


def open_partial(partial: Path, inputs: dict, force: bool) -> h5py.File | None:
    """The partial result to resume, open for appending, when its format, inputs (``inputs``:
    the attributes that make the run), status and checksums allow; else with ``force`` None (start
    over), without it :class:`NlromInputError` saying why."""
    try:
        f = h5py.File(partial, "a")
    except OSError as err:
        if force:
            return None
        raise NlromInputError(f"--resume {partial}: unreadable ({err}); use --force to start again") from None
    refusal = _refusal(f, partial, inputs)
    if refusal is None:
        return f
    f.close()
    if force:
        return None
    raise refusal


def rewind_to_checkpoint(f: h5py.File, records: int, revolutions: int) -> tuple[np.ndarray, ...]:
    """Drop the rows written after the last checkpoint (``records`` records and ``revolutions``
    revolution rows kept, the impact log to ``impacts_logged``); the checkpoint's state
    (u, v, a, active, engaged)."""
    for name, ds in f.items():
        keep = (
            int(f.attrs["impacts_logged"])
            if name.startswith("impact_")
            else revolutions
            if name.startswith("chunk_")
            else records
        )
        if isinstance(ds, h5py.Dataset) and ds.maxshape[0] is None and ds.shape[0] > keep:
            ds.resize(keep, axis=0)
    u, v, a, active, engaged = (f[f"checkpoint/{k}"][()] for k in CHECKPOINT)
    return u, v, a, active.astype(bool), engaged.astype(bool)


# ----------------------------------------------------------------------------- reader


@dataclass(frozen=True)
class RunResult:
    """A run result, finished or partial, as :func:`open_result` found it: its attributes and
    the names of its datasets; :meth:`read` reads one (in the layout of
    :data:`RESULT_FORMAT_VERSION`, whatever format the file has)."""

    path: Path
    format_version: int
    attrs: dict
    names: frozenset  #: the datasets the file holds (growing, fixed and checkpoint/*)

    def has(self, name: str) -> bool:
        """Whether :meth:`read` can give ``name`` (held, or migrated from an older format)."""
        return name in self.names or name in _MIGRATED

    def read(self, name: str, rows: slice = slice(None)) -> np.ndarray:
        """The rows ``rows`` of dataset ``name``. Older formats' layouts are migrated here:
        before format 4 the revolution rows held the steps only, ``chunk_end_record`` is their
        step count over the record stride; a file without revolution rows has none."""
        if name not in self.names and name not in _MIGRATED:
            raise NlromInputError(
                f"{self.path}: no dataset {name} (result format {self.format_version}; "
                f"format {RESULT_FORMAT_VERSION} has it): run it again with this nlrom"
            )
        with h5py.File(self.path, "r") as f:
            if name in self.names:
                return f[name][rows]
            if name == "chunk_end_record" and "chunk_end_step" in f:
                return (f["chunk_end_step"][()] // int(self.attrs.get("record_stride", 1)))[rows]
            return np.zeros(0, dtype=np.int64)[rows]

    def to_xarray(self):
        """An ``xarray.Dataset`` of the whole result: dimensions ``record`` (with the coordinate
        ``time_s``), ``slot``, ``impact``, ``pinion_revolution`` (one row per revolution run),
        ``planned_revolution`` (``revolution_substeps``), ``mesh_position`` (the slots' tables); each
        variable's unit in its attribute ``units``; the file's attributes as the dataset's, the
        case file's text as ``case_toml``. Needs xarray (``pip install 'nlrom[xarray]'``)."""
        try:
            import xarray as xr
        except ImportError:
            raise ImportError("RunResult.to_xarray needs xarray: pip install 'nlrom[xarray]'") from None
        variables = {}
        groups = (
            (RECORD_DATASETS, ("record",)),
            (SLOT_DATASETS, ("record", "slot")),
            (IMPACT_DATASETS, ("impact",)),
            (CHUNK_DATASETS, ("pinion_revolution",)),
            ((("slot_roll_m", "f8", "m"), ("slot_static_load_N", "f8", "N")), ("mesh_position", "slot")),
            ((("revolution_substeps", "i8", "1"),), ("planned_revolution",)),
        )
        for datasets, dims in groups:
            for name, _, unit in datasets:
                if self.has(name):
                    variables[name] = xr.Variable(dims, self.read(name), {"units": unit})
        time = variables.pop("time_s")
        attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in self.attrs.items()}
        if "case_toml" in self.names:
            attrs["case_toml"] = self.read("case_toml")[0].decode()
        return xr.Dataset(variables, coords={"time_s": time}, attrs=attrs)


#: datasets :meth:`RunResult.read` gives for older formats without them
_MIGRATED = ("chunk_end_record", "chunk_loss_steps")


def open_result(path: Path | str, check: bool = True) -> RunResult:
    """The run result ``path`` (finished or partial). ``check``: read every dataset once first, so
    that HDF5 checks each chunk's Fletcher-32 checksum (:func:`nlrom.io.integrity.check_datasets`).

    Raises
    ------
    NlromInputError
        Naming the file and what is wrong: unreadable, damaged, no nlrom run result, or of a format
        older than :data:`OLDEST_READABLE` or newer than :data:`RESULT_FORMAT_VERSION`.
    """
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            if check:
                check_datasets(f)
            attrs = dict(f.attrs)
            missing = [k for k in REQUIRED_ATTRS if k not in attrs]
            if missing:
                raise NlromInputError(f"{path}: not an nlrom result file: attribute {missing[0]} missing")
            names = []
            f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    except OSError as err:
        what = "data checksum mismatch (the file is damaged)" if "filter" in str(err).lower() else str(err)
        raise NlromInputError(f"{path}: cannot read the result file: {what}") from None
    version = int(attrs.get("format_version", 0))
    if not OLDEST_READABLE <= version <= RESULT_FORMAT_VERSION:
        newer = version > RESULT_FORMAT_VERSION
        raise NlromInputError(
            f"{path}: result format {version}: "
            + ("written by a newer nlrom" if newer else "too old to read")
            + f"; allowed: formats {OLDEST_READABLE} to {RESULT_FORMAT_VERSION}"
            + ("" if newer else " (run it again with this nlrom)")
        )
    missing = [name for name, _, _ in RECORD_DATASETS if name not in names]
    if missing:
        raise NlromInputError(f"{path}: not an nlrom result file: dataset {missing[0]} missing")
    return RunResult(path, version, attrs, frozenset(names))
