"""Integrity of the HDF5 files nlrom writes (``nlrom verify``): every dataset's checksum and the
inputs hashes of a run result, a ROM and a sweep catalogue (docs/files.md).

Every numeric dataset of these files carries HDF5's Fletcher-32 filter, which HDF5 checks when
a chunk is read: :func:`check_datasets` reads every stored chunk of every dataset once (memory
bounded by one chunk) and names the first whose checksum fails. The inputs hashes are the
16-hex-digit ``content_hash`` values that decide whether a file may be reused or resumed; a run
result of format 5 on also keeps ``inputs_checksum``, the hash of its inputs attributes
(:func:`inputs_checksum`), so that a damaged hash or torque is found too.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import h5py
import numpy as np

from nlrom.case import content_hash
from nlrom.errors import NlromInputError

#: the attributes that make a run (``nlrom.dynamics.run.run_inputs``), guarded by ``inputs_checksum``
RUN_INPUTS = ("case_hash", "rom_hash", "torque_Nm", "manoeuvre_hash", "dynamics_hash", "format_version")
#: the inputs-hash attributes of each kind of file
HASH_KEYS = {
    "run result": ("case_hash", "rom_hash", "manoeuvre_hash", "dynamics_hash"),
    "ROM": ("inputs_hash",),
    "sweep catalogue": (),
}
_HASH = re.compile(r"[0-9a-f]{16}")
_FLETCHER32 = h5py.h5z.FILTER_FLETCHER32


def inputs_checksum(attrs) -> str:
    """The hash of a run result's :data:`RUN_INPUTS` attributes, as written and as read back."""
    return content_hash({k: np.asarray(attrs[k]).item() for k in RUN_INPUTS})


def file_kind(f: h5py.File) -> str:
    """Which nlrom file ``f`` is, by its root's attributes: a key of :data:`HASH_KEYS`.

    Raises
    ------
    NlromInputError
        When they are none of these.
    """
    attrs = f.attrs
    if "dynamics_hash" in attrs or "steps_done" in attrs:
        return "run result"
    if "inputs_hash" in attrs and "dim" in attrs:
        return "ROM"
    if "columns" in attrs and "sweep" in attrs:
        return "sweep catalogue"
    raise NlromInputError(
        f"{f.filename}: not an nlrom run result, ROM or sweep catalogue (its attributes are none of these)"
    )


def check_inputs(f: h5py.File, kind: str) -> None:
    """Refuse inputs hashes that are missing or malformed, a run result whose ``inputs_checksum``
    does not match its inputs, and a catalogue whose listed columns are missing.

    Raises
    ------
    NlromInputError
        Naming the attribute (or column) and what is wrong with it.
    """
    attrs = f.attrs
    for key in HASH_KEYS[kind]:
        value = attrs.get(key)
        if not isinstance(value, str) or not _HASH.fullmatch(value):
            raise NlromInputError(f"{f.filename}: attribute {key} = {value!r}: allowed: a 16-hex-digit inputs hash")
    if kind == "run result" and "inputs_checksum" in attrs:  # format 5 on
        missing = [k for k in RUN_INPUTS if k not in attrs]
        if missing:
            raise NlromInputError(f"{f.filename}: attribute {missing[0]} missing (it makes the run)")
        if attrs["inputs_checksum"] != inputs_checksum(attrs):
            raise NlromInputError(
                f"{f.filename}: attributes {', '.join(RUN_INPUTS)}: they do not match their inputs_checksum "
                "(the file is damaged)"
            )
    if kind == "sweep catalogue":
        missing = [c for c in json.loads(attrs["columns"]) if c not in f]
        if missing:
            raise NlromInputError(f"{f.filename}: column {missing[0]} listed in the attribute columns has no dataset")


def _datasets(f: h5py.File) -> list[h5py.Dataset]:
    found = []
    f.visititems(lambda name, obj: found.append(obj) if isinstance(obj, h5py.Dataset) else None)
    return found


def _has_checksum(ds: h5py.Dataset) -> bool:
    plist = ds.id.get_create_plist()
    return any(plist.get_filter(i)[0] == _FLETCHER32 for i in range(plist.get_nfilters()))


def _read_every_chunk(ds: h5py.Dataset) -> int:
    """Read all of ``ds``, one stored chunk at a time (HDF5 checks each chunk's checksum); its
    stored bytes."""
    for block in ds.iter_chunks() if ds.chunks is not None and ds.size else [()]:
        ds[block]
    return ds.id.get_storage_size()


def check_datasets(f: h5py.File) -> dict:
    """Read every dataset of ``f`` whole, so that HDF5 checks every chunk's Fletcher-32 checksum.

    Returns
    -------
    dict
        ``datasets`` (how many), ``unchecked`` (the names of those without a checksum, such as
        variable-length strings) and ``bytes`` (stored bytes read).

    Raises
    ------
    NlromInputError
        Naming the file and the first dataset that fails to read (a checksum mismatch: the file
        is damaged).
    """
    datasets, unchecked, stored = _datasets(f), [], 0
    for ds in datasets:
        try:
            stored += _read_every_chunk(ds)
        except (OSError, ValueError) as err:
            why = "checksum mismatch (the file is damaged)" if "filter" in str(err).lower() else str(err)
            raise NlromInputError(f"{f.filename}: dataset {ds.name.lstrip('/')}: {why}") from None
        if not _has_checksum(ds):
            unchecked.append(ds.name.lstrip("/"))
    return {"datasets": len(datasets), "unchecked": unchecked, "bytes": stored}


def verify(path: Path | str) -> dict:
    """Check the file ``path`` (a run result, ROM or sweep catalogue): its inputs hashes
    (:func:`check_inputs`), then every dataset's checksum (:func:`check_datasets`).

    Returns
    -------
    dict
        ``file``, ``kind``, ``format_version`` (None where the kind has none) and the counts of
        :func:`check_datasets`.

    Raises
    ------
    NlromInputError
        Naming the file and the first damaged dataset or attribute, or saying that it is no
        readable nlrom file.
    """
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            kind = file_kind(f)
            check_inputs(f, kind)
            version = f.attrs.get("format_version")
            summary = {"file": str(path), "kind": kind, "format_version": None if version is None else int(version)}
            return summary | check_datasets(f)
    except OSError as err:
        raise NlromInputError(f"{path}: not a readable HDF5 file ({err})") from None


def file_of_case(path: Path | str, case_hash: str, status: str = "complete") -> bool:
    """Whether ``path`` is a result (run or lumped) of the case ``case_hash`` with ``status``
    (``complete``: finished; ``running``: a partial that may resume); False for any other file,
    a damaged one, or none."""
    path = Path(path)
    if not path.exists():
        return False
    try:
        with h5py.File(path, "r") as f:
            return f.attrs.get("status") == status and f.attrs.get("case_hash") == case_hash
    except OSError:
        return False
