"""What a Dask worker runs for a sweep: the shared preprocessing and the points.

Both are plain module-level functions of plain arguments, so the same code runs on a local
worker, on a remote one (same nlrom installation, shared file system) and serially in this
process; the results are bit-identical.

- :func:`prepare_geometry`: the Craig-Bampton ROM of one geometry in the sweep's
  ``preprocessing/<key>/`` folder (reused when it is there, copied from the ordinary mesh cache
  when that holds a ROM of the same inputs, else built), once for every point that shares it.
- :func:`run_point`: one point: ``nlrom run`` (``simulate`` on the point's case and that ROM) or
  the lumped run-up. Each writes its HDF5 result as ``<file>.partial`` and renames it when
  complete. A point that fails (bad input, a diverged run, any exception) writes
  ``<result>.failed.json`` with its message and returns a failed record; it never raises, so
  the other points go on.

The headline results that the catalogue and ``nlrom sweep-report`` read from the result files
are here too (their spectrograms: :func:`nlrom.post.spectrogram.spectrogram`).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
import traceback
from dataclasses import dataclass
from pathlib import Path


from nlrom import __version__
from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.io.integrity import file_of_case
from nlrom.io.lumped import open_lumped_result, write_lumped_result
from nlrom.post.spectrogram import order_tracked_harmonics

#: headline columns of the catalogue, per study, and the units of each
HEADLINES = {
    "run": ("peak_mean_dte_um", "speed_at_peak_rpm", "peak_p2p_dte_um", "impacts", "contact_loss_steps", "mesh_cycles"),
    "lumped-runup": (
        "peak_acceleration_rms_m_s2",
        "speed_at_peak_acceleration_rpm",
        "peak_amplitude_um",
        "peak_speed_rpm",
        "contact_loss_events",
    ),
}


@dataclass(frozen=True)
class PointTask:
    """Everything a worker needs for one point (absolute paths on the shared file system)."""

    index: int
    point: str  #: the point's hash (its file names)
    study: str
    case_file: str
    result_file: str
    torque: float | None
    preprocessing_dir: str | None = None
    label: str = ""
    topic: str | None = None  #: Dask event topic for the progress display

    @property
    def failure_file(self) -> Path:
        return failure_path(self.result_file)


def failure_path(result_file) -> Path:
    result_file = Path(result_file)
    return result_file.with_name(result_file.stem + ".failed.json")


def error_text(err: BaseException) -> str:
    """One line: the message of bad input as it is, otherwise with the exception's type."""
    text = str(err) if isinstance(err, NlromInputError) else f"{type(err).__name__}: {err}"
    return " ".join(text.split()) or type(err).__name__


def _event(topic: str | None, **message) -> None:
    """Tell the sweep's client (Dask event) that a task started or ended; silent outside Dask."""
    if topic is None:
        return
    try:
        from distributed import get_worker

        get_worker().log_event(topic, message)
    except (ImportError, ValueError):
        pass


def _write_json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(data, indent=2, default=float))
    os.replace(tmp, path)


# ----------------------------------------------------------------------------- preprocessing


def _matching_rom(path: Path, case):
    """The ROM at ``path`` when it was built from this case's ROM inputs (their hash covers the
    stiffness table's torques)."""
    from nlrom.reduction.rom import load_rom, rom_inputs_hash

    return load_rom(path, rom_inputs_hash(case, case.rom.positions_per_mesh)) if path.exists() else None


def prepare_geometry(
    case_file: str, preprocessing_dir: str, cache_dir: str | None = None, topic: str | None = None
) -> dict:
    """The ROM of ``case_file``'s geometry in ``preprocessing_dir`` (see the module docstring).

    Returns ``{"error": None | message, "source": "reused" | "copied" | "built", "wall_s"}``."""
    from nlrom.reduction.rom import reduced_model, rom_path

    _event(topic, kind="rom", state="start")
    start = time.perf_counter()
    out = {"error": None, "source": None, "case_file": case_file}
    try:
        case = load_case(case_file)
        target = rom_path(case, case.rom.positions_per_mesh, preprocessing_dir)
        if _matching_rom(target, case) is not None:
            out["source"] = "reused"
        else:
            cached = rom_path(case, case.rom.positions_per_mesh, cache_dir) if cache_dir else None
            if cached is not None and _matching_rom(cached, case) is not None:
                target.parent.mkdir(parents=True, exist_ok=True)
                tmp = target.with_name(target.name + ".partial")
                shutil.copyfile(cached, tmp)
                os.replace(tmp, target)
                out["source"] = "copied"
            else:
                reduced_model(case, None, preprocessing_dir)
                out["source"] = "built"
    except Exception as err:  # reported with every point of this geometry
        out["error"] = "preprocessing (ROM) failed: " + error_text(err)
    out["wall_s"] = time.perf_counter() - start
    _event(topic, kind="rom", state="end")
    return out


# ----------------------------------------------------------------------------- points


def _run_nlrom(case, task: PointTask) -> None:
    from nlrom.dynamics.run import simulate
    from nlrom.reduction.rom import reduced_model

    output = Path(task.result_file)
    partial = output.with_name(output.name + ".partial")
    if partial.exists() and not file_of_case(partial, case.inputs_hash, "running"):
        partial.unlink()  # resume a run that was stopped, never one that diverged or another case's
    rom, _ = reduced_model(case, None, task.preprocessing_dir or "meshes")
    simulate(case, rom, task.torque, output, resume=True, force=True, progress=False)  # the point is to be (re)run


def lumped_result_data(case, runup, wall_s: float) -> tuple[dict, dict]:
    """The attributes and datasets of a lumped point's result (:mod:`nlrom.io.lumped`): the
    run-up summary's scalars, the envelope and an order-tracked spectrogram of d2 lambda/dt2."""
    summary = runup.summary()
    result = runup.result
    _, acceleration = result.force_and_acceleration()
    phase = result.model.pinion_teeth * (result.speed_start * result.time + 0.5 * result.acceleration * result.time**2)
    speeds, harmonics = order_tracked_harmonics(acceleration, phase, result.pinion_speed * 30 / math.pi)
    attrs = {key: value for key, value in summary.items() if isinstance(value, (int, float, str))}
    attrs |= dict(
        nlrom_version=__version__,
        study="lumped-runup",
        case_name=case.name,
        case_hash=case.inputs_hash,
        status="complete",
        wall_s=wall_s,
        case_toml=Path(case.path).read_text(),
        peak_amplitude_um=summary["peak_amplitude"],
    )
    arrays = {
        "speed_bins_rpm": runup.speed_bins_rpm,
        "dte_amplitude_um": runup.dte_amplitude * 1e6,
        "acceleration_rms_m_s2": runup.acceleration_rms,
        "spectrogram/speed_rpm": speeds,
        "spectrogram/harmonics_m_s2": harmonics,
    }
    return attrs, arrays


def _run_lumped(case, task: PointTask, start: float) -> None:
    from nlrom.lumped.runup import run_up

    runup = run_up(case, torque=task.torque)
    write_lumped_result(Path(task.result_file), *lumped_result_data(case, runup, time.perf_counter() - start))


def run_point(task: PointTask, geometry: dict | None = None) -> dict:
    """Run one point (see the module docstring); ``geometry`` is :func:`prepare_geometry`'s
    answer for NL-ROM points. Returns ``{"point", "status": "done" | "failed", "error", "wall_s"}``."""
    _event(task.topic, kind="point", state="start", point=task.point)
    start = time.perf_counter()
    record = {"point": task.point, "index": task.index, "status": "done", "error": None}
    try:
        if geometry is not None and geometry.get("error"):
            raise NlromInputError(geometry["error"])
        case = load_case(task.case_file)
        if task.study == "run":
            _run_nlrom(case, task)
        else:
            _run_lumped(case, task, start)
    except Exception as err:  # a failing point is reported and never stops the others
        record.update(status="failed", error=error_text(err))
        if not isinstance(err, NlromInputError):
            record["traceback"] = traceback.format_exc()
    record["wall_s"] = time.perf_counter() - start
    failure = task.failure_file
    if record["status"] == "failed":
        _write_json(failure, record | {"label": task.label, "case_file": task.case_file})
    elif failure.exists():
        failure.unlink()
    _event(task.topic, kind="point", state="end", point=task.point, status=record["status"])
    return record


# ----------------------------------------------------------------------------- reading results


def headline(path, study: str) -> dict:
    """The catalogue's headline results of a finished point (``nlrom report``'s metrics for
    NL-ROM runs, the run-up's RMS and DTE peaks for lumped points) and its wall time."""
    if study == "run":
        from nlrom.post.dte import report

        summary = report(path).summary()
        out = {k: summary[k] for k in HEADLINES[study]}
        out["wall_s"] = summary["wall_s"]
        return out
    attrs = open_lumped_result(path).attrs
    out = {k: attrs[k].item() if hasattr(attrs[k], "item") else attrs[k] for k in HEADLINES[study]}
    out["wall_s"] = float(attrs["wall_s"])
    return out
