"""The sweep's catalogue: one row per point with its inputs, status and headline results.

Written after every invocation from the files in the sweep folder (so it is complete however
many invocations the sweep took) as ``catalogue.csv`` and ``catalogue.h5``, both atomically.
Columns: ``index, point, status, error, wall_s``, the varied parameters (their keys, file units),
``torque_Nm``, the headline results of the study (:data:`nlrom.sweep.runners.HEADLINES`: peak mean
DTE and its speed, peak-to-peak, impacts, contact-loss steps for NL-ROM runs; RMS and DTE peaks
for lumped run-ups), then ``case_file``, ``result_file`` (relative to the sweep folder) and
``geometry`` (the preprocessing group). ``status`` is ``done``,
``failed`` (``error`` says why) or ``pending`` (not run yet: the sweep was stopped).

The files' layout, writer and reader: :mod:`nlrom.io.catalogue`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path


from nlrom import __version__
from nlrom.io.catalogue import write_catalogue_files
from nlrom.io.integrity import file_of_case
from nlrom.sweep.runners import HEADLINES, failure_path, headline
from nlrom.sweep.spec import TORQUE, Point, SweepSpec

FIXED_COLUMNS = ("index", "point", "status", "error", "wall_s")
FILE_COLUMNS = ("case_file", "result_file", "geometry")


def _cell(value):
    if isinstance(value, list):
        return ";".join(str(v) for v in value)
    return value


def catalogue_rows(spec: SweepSpec, points: list[Point], output: Path, records: dict[str, dict]) -> list[dict]:
    """The rows (see the module docstring); ``records``: this invocation's point records."""
    parameters = spec.parameters
    rows = []
    for p in points:
        result = output / "results" / f"{p.hash}.h5"
        row = {"index": p.index, "point": p.hash, "status": "pending", "error": "", "wall_s": math.nan}
        row.update({key: _cell(p.values[key]) for key in parameters})
        if TORQUE not in parameters:
            row[TORQUE] = p.torque if p.torque is not None else math.nan
        row.update({key: math.nan for key in HEADLINES[spec.study]})
        record = records.get(p.hash)
        if p.error is not None:
            row.update(status="failed", error=p.error)
        elif file_of_case(result, p.case.inputs_hash):
            row.update(headline(result, spec.study), status="done")
        elif record is not None and record["status"] == "failed":
            row.update(status="failed", error=record["error"], wall_s=record.get("wall_s", math.nan))
        elif failure_path(result).exists():
            saved = json.loads(failure_path(result).read_text())
            row.update(status="failed", error=saved.get("error", ""), wall_s=saved.get("wall_s", math.nan))
        row.update(
            case_file=f"points/{p.hash}.toml",
            result_file=f"results/{p.hash}.h5" if row["status"] == "done" else "",
            geometry=p.geometry or "",
        )
        rows.append(row)
    return rows


def write_catalogue(spec: SweepSpec, points: list[Point], output: Path, records: dict[str, dict]):
    """Write ``catalogue.csv`` and ``catalogue.h5`` into ``output``; returns (rows, paths)."""
    rows = catalogue_rows(spec, points, output, records)
    parameters = spec.parameters + ([] if TORQUE in spec.parameters else [TORQUE])
    columns = list(FIXED_COLUMNS) + parameters + list(HEADLINES[spec.study]) + list(FILE_COLUMNS)
    output.mkdir(parents=True, exist_ok=True)
    attrs = dict(
        nlrom_version=__version__,
        sweep=spec.name,
        description=spec.description,
        study=spec.study,
        sweep_toml=spec.text,
        base_case=spec.base_path,
        parameters=json.dumps(spec.parameters),
        headlines=json.dumps(list(HEADLINES[spec.study])),
    )
    return rows, write_catalogue_files(output, rows, columns, attrs)
