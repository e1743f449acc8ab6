"""The sweep catalogue (``catalogue.csv`` and ``catalogue.h5`` in a sweep folder): its writer
and reader; the rows themselves are made by :mod:`nlrom.sweep.catalogue`.

The HDF5 file holds one dataset per column along the dimension ``index`` (a dimension scale:
the layout netCDF-4 readers expect of a table), strings as UTF-8, missing numbers as NaN; its
attributes list the columns, the parameters, the study and the sweep file's text, and the
format version :data:`CATALOGUE_FORMAT_VERSION` (a file without it is format 1, the same
layout). Both files are written under a temporary name and renamed.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import NamedTuple

import h5py
import numpy as np

from nlrom.errors import NlromInputError
from nlrom.io.atomic import atomic_path

CATALOGUE_FORMAT_VERSION = 1


class Catalogue(NamedTuple):
    """A sweep catalogue as :func:`read_catalogue` found it: one dict per point (the columns'
    values) and the file's attributes (``columns``, ``parameters`` and ``headlines`` as lists)."""

    rows: list[dict]
    attrs: dict


def _write_csv(path: Path, rows: list[dict], columns: list[str]) -> None:
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow(
                {
                    k: ("" if isinstance(v, float) and math.isnan(v) else repr(v) if isinstance(v, float) else v)
                    for k, v in row.items()
                }
            )


def _column_array(values: list):
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    if all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.float64)
    encoded = [str(v).encode("utf-8") for v in values]  # fixed-length UTF-8: Fletcher-32 guards it
    return np.array(encoded, dtype=f"S{max(1, *(len(e) for e in encoded))}")


def _write_h5(path: Path, rows: list[dict], columns: list[str], attrs: dict) -> None:
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs.update(attrs)
        f.attrs.update(format_version=CATALOGUE_FORMAT_VERSION, columns=json.dumps(columns))
        index = f.create_dataset("index", data=np.array([r["index"] for r in rows], dtype=np.int64), fletcher32=True)
        index.make_scale("index")
        for column in columns[1:]:
            data = _column_array([r[column] for r in rows])
            ds = f.create_dataset(column, data=data, fletcher32=True)  # every column, text too
            ds.dims[0].attach_scale(index)


def write_catalogue_files(folder: Path, rows: list[dict], columns: list[str], attrs: dict) -> list[Path]:
    """``catalogue.csv`` and ``catalogue.h5`` of ``rows`` (dicts with every one of ``columns``,
    the first ``index``) in ``folder``, the HDF5 file with ``attrs``; their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    csv_path, h5_path = folder / "catalogue.csv", folder / "catalogue.h5"
    _write_csv(csv_path, rows, columns)
    _write_h5(h5_path, rows, columns, attrs)
    return [csv_path, h5_path]


def read_catalogue(path: Path | str) -> Catalogue:
    """The :class:`Catalogue` of a ``catalogue.h5`` (or of the sweep folder that holds one)."""
    path = Path(path)
    if path.is_dir():
        path = path / "catalogue.h5"
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: f.attrs[k] for k in f.attrs}
            version = int(attrs.get("format_version", 1))  # format 1 was written without the attribute
            if version > CATALOGUE_FORMAT_VERSION:
                raise NlromInputError(
                    f"{path}: sweep catalogue format {version}: written by a newer nlrom; allowed: format "
                    f"{CATALOGUE_FORMAT_VERSION} (run the sweep again to rewrite it)"
                )
            columns = json.loads(attrs["columns"])
            data = {c: f[c][()] for c in columns}
        for key in ("columns", "parameters", "headlines"):
            attrs[key] = json.loads(attrs[key])
    except (OSError, KeyError, ValueError) as err:
        raise NlromInputError(
            f"{path}: not a readable sweep catalogue ({type(err).__name__}: {err}); run the sweep again to rewrite it"
        ) from None
    decoded = {
        c: [v.decode() if isinstance(v, bytes) else v.item() if hasattr(v, "item") else v for v in data[c]]
        for c in columns
    }
    rows = [{c: decoded[c][i] for c in columns} for i in range(len(decoded["index"]))]
    return Catalogue(rows, attrs)
