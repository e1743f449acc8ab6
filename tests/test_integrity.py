"""Integrity of what nlrom writes (issue 31): one writer per result (a second ``run --force`` or
``--resume`` on a result that another process is writing is refused before it touches any file,
and the first finishes a valid result), runs of more than 10,000 pinion revolutions (no list
that grows with the run is an HDF5 attribute, which stops at 64 KB), and ``nlrom verify``,
which finds a flipped byte in any dataset of a result, a ROM and a sweep catalogue."""

import dataclasses
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.cli import main
from nlrom.dynamics.lock import lock_path, output_lock
from nlrom.dynamics.run import WRITE_STEPS, Manoeuvre, run_inputs, run_settings, simulate, step_plan
from nlrom.io.integrity import RUN_INPUTS
from nlrom.reduction.rom import build_rom, load_rom, save_rom

from conftest import CASES, DATA, killed_run, one_line

SHORT = Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15)  #: three pinion revolutions of the demo pair
LONG_REVOLUTIONS = 10_050  #: past the ~8,190 at which the per-revolution attribute overflowed
SLOW_RPM = 500.0  #: the 2-position demo pair runs without contact loss at one step per position


def run_cli(capsys, *argv):
    """Exit code, stdout and stderr of ``nlrom argv``."""
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture(scope="module")
def good_result(frozen_demo_rom, tmp_path_factory):
    case, rom = frozen_demo_rom
    return simulate(case, rom, 20.0, tmp_path_factory.mktemp("good") / "run.h5", SHORT, progress=False)


# ---------------------------------------------------------------- one writer per result

WRITER = """
import math, sys, time
from pathlib import Path
import nlrom.dynamics.run as run
from nlrom.case import load_case
from nlrom.reduction.rom import load_rom

target, ready, go = (Path(a) for a in sys.argv[1:4])
real = run.append_rows

def paused(f, data):  # after its first rows, the run waits (file open, lock held) for the test
    real(f, data)
    if not ready.exists():
        f.flush()
        ready.write_text("paused")
        while not go.exists():
            time.sleep(0.02)

run.append_rows = paused
case, rom = load_case(sys.argv[4]), load_rom(sys.argv[5])
run.simulate(case, rom, 20.0, target, run.Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15),
             force=True, progress=False)
"""


def _wait_for(path: Path, process: subprocess.Popen, timeout: float = 600.0) -> None:
    """Until ``path`` exists (the writer may first compile the stepper); fails if it exits."""
    start = time.monotonic()
    while not path.exists():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() - start < timeout
        time.sleep(0.05)


def test_a_second_writer_is_refused_and_the_first_run_completes(frozen_demo_rom, good_result, tmp_path, capsys):
    target = tmp_path / "run.h5"
    partial, ready, go = target.with_name("run.h5.partial"), tmp_path / "ready", tmp_path / "go"
    writer = subprocess.Popen(
        [sys.executable, "-c", WRITER, target, ready, go, CASES / "demo.toml", DATA / "demo_rom_8.h5"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        _wait_for(ready, writer)
        before = partial.read_bytes()
        assert lock_path(target).read_text().strip() == str(writer.pid)
        for flags in (["--force"], ["--resume"], ["--resume", "--force"]):
            code, _, err = run_cli(capsys, "run", CASES / "demo.toml", "--torque", 20, "-o", target, *flags)
            assert code == 2 and one_line(err), (flags, err)
            assert str(target) in err and "another nlrom process" in err and str(writer.pid) in err
        case, rom = frozen_demo_rom
        with pytest.raises(NlromInputError, match="another nlrom process"):  # the library call too
            simulate(case, rom, 20.0, target, SHORT, force=True, progress=False)
        assert partial.read_bytes() == before and not target.exists()
        assert sorted(p.name for p in tmp_path.iterdir()) == ["ready", "run.h5.lock", "run.h5.partial"]
    finally:
        go.write_text("go")
        out, err = writer.communicate(timeout=600)
    assert writer.returncode == 0, err
    assert target.exists() and not partial.exists() and not lock_path(target).exists()
    code, out, err = run_cli(capsys, "verify", target)
    assert code == 0 and "OK" in out
    code, out, _ = run_cli(capsys, "report", target, "--json")
    assert code == 0 and json.loads(out)["status"] == "complete"
    with h5py.File(target) as a, h5py.File(good_result) as b:
        assert np.array_equal(a["dte_m"][()], b["dte_m"][()])  # the first run's result, whole and right


def test_a_stale_lock_of_a_dead_process_is_taken_over(frozen_demo_rom, good_result, tmp_path):
    case, rom = frozen_demo_rom
    target = tmp_path / "run.h5"
    lock_path(target).write_text("999999999\n")  # left behind: nobody holds its flock
    simulate(case, rom, 20.0, target, SHORT, progress=False)
    assert not lock_path(target).exists()
    with h5py.File(target) as a, h5py.File(good_result) as b:
        assert np.array_equal(a["dte_m"][()], b["dte_m"][()])
    with pytest.raises(NlromInputError, match="--force"):  # a refused run leaves no lock behind
        simulate(case, rom, 20.0, target, SHORT, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5"]
    with output_lock(target):  # held (another open file description, as another process's)
        with pytest.raises(NlromInputError, match="another nlrom process"):
            with output_lock(target):
                pass
    assert not lock_path(target).exists()


# ---------------------------------------------------------------- long runs


@pytest.fixture(scope="module")
def two_position_pair(tmp_path_factory):
    """The demo pair's ROM at 2 positions and one step per position: a pinion revolution is 40
    steps, 2 records per mesh cycle."""
    case = load_case(CASES / "demo.toml")
    case = dataclasses.replace(
        case,
        name="demo_2",
        rom=dataclasses.replace(case.rom, positions_per_mesh=2),
        dynamics=dataclasses.replace(case.dynamics, steps_per_position=1),
    )
    return case, build_rom(case, 2, tmp_path_factory.mktemp("meshes"))


def _steady(revolutions: int) -> Manoeuvre:
    speed = SLOW_RPM * math.pi / 30
    return Manoeuvre(speed, speed, revolutions * 60 / SLOW_RPM)


@pytest.fixture(scope="module")
def long_run(two_position_pair, tmp_path_factory):
    """10,050 pinion revolutions, killed half-way (between two writes of the file) and resumed."""
    case, rom = two_position_pair
    target = tmp_path_factory.mktemp("long") / "long.h5"
    import nlrom.dynamics.run as run_module

    writes = math.ceil(LONG_REVOLUTIONS / math.ceil(WRITE_STEPS / 40))  # 40 steps per revolution
    with pytest.MonkeyPatch.context() as monkeypatch:  # three appends per write of the file
        run = lambda: simulate(case, rom, 20.0, target, _steady(LONG_REVOLUTIONS), progress=False)  # noqa: E731
        killed_run(monkeypatch, run_module, run, 3 * (writes // 2) + 1)
    partial = target.with_name(target.name + ".partial")
    with h5py.File(partial) as f:
        killed_at = int(f.attrs["steps_done"])
    simulate(case, rom, 20.0, target, _steady(LONG_REVOLUTIONS), resume=True, progress=False)
    return target, killed_at


def test_a_run_of_more_than_10000_revolutions_writes_resumes_and_reports(two_position_pair, long_run, capsys):
    case, rom = two_position_pair
    target, killed_at = long_run
    plan = step_plan(case, 2, _steady(LONG_REVOLUTIONS), run_settings(case)["resolved_frequency"])
    with h5py.File(target) as f:
        assert f.attrs["status"] == "complete" and f.attrs["steps_done"] == f.attrs["total_steps"] == plan.total
        assert 0.3 * plan.total < killed_at < 0.7 * plan.total  # it was killed half-way and resumed
        assert len(f["revolution_substeps"]) == len(f["chunk_end_step"]) == LONG_REVOLUTIONS
        assert np.array_equal(f["chunk_end_step"][()], np.cumsum(plan.steps))
        assert f["chunk_end_record"][-1] == len(f["dte_m"]) == plan.records
        angle = f["pinion_angle_rad"][()]  # no row lost or repeated at the resume: one record per step
        assert np.allclose(np.diff(angle), 2 * math.pi / (case.pinion.teeth * 2), rtol=1e-9)
        assert np.allclose(f["speed_rpm"][()], SLOW_RPM) and f.attrs["contact_loss_steps"] == 0
    code, out, _ = run_cli(capsys, "report", target, "--json")
    summary = json.loads(out)
    assert code == 0 and summary["status"] == "complete"
    assert summary["gear_revolutions"] == plan.records // (case.gear.teeth * plan.samples)
    assert summary["speed_range_rpm"] == pytest.approx([SLOW_RPM, SLOW_RPM])
    code, out, _ = run_cli(capsys, "verify", target)
    assert code == 0 and "OK" in out


def _attribute_shapes(path: Path) -> dict:
    with h5py.File(path) as f:
        return {k: np.shape(v) for k, v in f.attrs.items()}


def test_no_attribute_grows_with_the_run(two_position_pair, long_run, tmp_path):
    """Every attribute of a 10,050-revolution result has the shape it has in a 100-revolution
    one: scalars and strings, and the Campbell modes (one per mode)."""
    case, rom = two_position_pair
    short = simulate(case, rom, 20.0, tmp_path / "short.h5", _steady(100), progress=False)
    shapes = _attribute_shapes(long_run[0])
    assert shapes == _attribute_shapes(short)
    assert {k for k, s in shapes.items() if s != ()} == {"campbell_modes_Hz", "campbell_participation"}


# ---------------------------------------------------------------- verify


def _flip_in(path: Path, dataset: str) -> Path:
    """A copy of ``path`` with one byte of ``dataset``'s first stored chunk flipped, written into
    the file's bytes (the checksum is left as it was)."""
    damaged = path.with_name(f"{path.stem}_{dataset.replace('/', '_')}{path.suffix}")
    shutil.copyfile(path, damaged)
    with h5py.File(damaged) as f:
        info = f[dataset].id.get_chunk_info(0)
    with open(damaged, "r+b") as raw:
        raw.seek(info.byte_offset + (info.size - 4) // 2)  # inside the data, before its checksum
        byte = raw.read(1)
        raw.seek(-1, os.SEEK_CUR)
        raw.write(bytes([byte[0] ^ 0xFF]))
    return damaged


def _stored_datasets(path: Path) -> list[str]:
    names = []
    with h5py.File(path) as f:
        f.visititems(
            lambda name, obj: (
                names.append(name) if isinstance(obj, h5py.Dataset) and obj.chunks and obj.id.get_num_chunks() else None
            )
        )
    return names


def _assert_every_flip_is_found(path: Path, capsys) -> list[str]:
    """Flip a byte in each stored dataset of ``path`` in turn: verify exits 2 naming it; the
    untouched file verifies with exit 0 and every dataset checksummed. Returns the datasets."""
    code, out, err = run_cli(capsys, "verify", path, "--json")
    assert code == 0 and err == "" and json.loads(out)["unchecked"] == []
    names = _stored_datasets(path)
    for name in names:
        damaged = _flip_in(path, name)
        code, out, err = run_cli(capsys, "verify", damaged)
        assert code == 2 and one_line(err) and f"dataset {name}:" in err and str(damaged) in err, (name, err)
        assert out == ""
        damaged.unlink()
    return names


def test_verify_finds_a_flipped_byte_in_every_dataset_of_a_result(good_result, tmp_path, capsys):
    result = shutil.copyfile(good_result, tmp_path / "run.h5")
    code, out, _ = run_cli(capsys, "verify", result)
    assert code == 0 and out.startswith(f"{result}: OK: run result (format 6)")
    names = _assert_every_flip_is_found(result, capsys)
    assert {"time_s", "position", "contact_force_N", "checkpoint/u", "revolution_substeps", "case_toml"} <= set(names)
    for name in ("time_s", "position", "contact_force_N"):  # not read by the report, checked by it
        code, _, err = run_cli(capsys, "report", _flip_in(result, name))
        assert code == 2 and one_line(err) and f"dataset {name}:" in err


def test_verify_finds_damaged_inputs_hashes(frozen_demo_rom, good_result, tmp_path, capsys):
    case, rom = frozen_demo_rom
    plan = step_plan(case, len(rom.positions), SHORT, run_settings(case)["resolved_frequency"])
    assert tuple(run_inputs(case, rom, 20.0, SHORT, run_settings(case), 0.6, plan)) == RUN_INPUTS  # all guarded
    for key, value in (("case_hash", "0123456789abcdef"), ("rom_hash", "not a hash"), ("torque_Nm", 21.0)):
        damaged = shutil.copyfile(good_result, tmp_path / f"{key}.h5")
        with h5py.File(damaged, "a") as f:
            f.attrs[key] = value
        code, _, err = run_cli(capsys, "verify", damaged)
        assert code == 2 and one_line(err) and key in err, (key, err)
    damaged = shutil.copyfile(good_result, tmp_path / "no_torque.h5")
    with h5py.File(damaged, "a") as f:
        del f.attrs["torque_Nm"]
    code, _, err = run_cli(capsys, "verify", damaged)
    assert code == 2 and one_line(err) and "torque_Nm missing" in err


def test_verify_finds_a_flipped_byte_in_every_dataset_of_a_rom(tmp_path, capsys):
    rom = save_rom(load_rom(DATA / "demo_rom_8.h5"), tmp_path / "rom_8.h5")
    names = _assert_every_flip_is_found(rom, capsys)
    assert {"pinion/stiffness", "gear/transfer", "slot_load", "ste"} <= set(names)


@pytest.fixture(scope="module")
def catalogue(tmp_path_factory) -> Path:
    """The catalogue of the demo sweep's four points before any ran."""
    from nlrom.sweep.catalogue import write_catalogue
    from nlrom.sweep.spec import expand_points, load_sweep

    spec = load_sweep(CASES / "sweeps" / "demo_torque_web.toml")
    output = tmp_path_factory.mktemp("sweep")
    write_catalogue(spec, expand_points(spec), output, {})
    return output / "catalogue.h5"


def test_verify_finds_a_flipped_byte_in_every_dataset_of_a_catalogue(catalogue, tmp_path, capsys):
    path = shutil.copyfile(catalogue, tmp_path / "catalogue.h5")
    code, out, _ = run_cli(capsys, "verify", path, "--json")
    summary = json.loads(out)
    assert code == 0 and summary["kind"] == "sweep catalogue"
    names = _stored_datasets(path)
    with h5py.File(path) as f:
        assert {f[name].dtype.kind for name in names} >= {"i", "f", "S"}  # numbers and text columns
    assert {"index", "torque_Nm", "wall_s", "status", "case_file"} <= set(names)
    for name in names:
        damaged = _flip_in(path, name)
        code, _, err = run_cli(capsys, "verify", damaged)
        assert code == 2 and one_line(err) and f"dataset {name}:" in err, (name, err)


def test_every_dataset_of_a_catalogue_carries_a_checksum(catalogue, capsys):
    code, out, _ = run_cli(capsys, "verify", catalogue, "--json")
    assert code == 0 and json.loads(out)["unchecked"] == []


def test_resume_checks_every_dataset_of_the_partial(frozen_demo_rom, good_result, tmp_path, monkeypatch):
    case, rom = frozen_demo_rom
    import nlrom.dynamics.run as run_module

    target = tmp_path / "run.h5"
    killed_run(monkeypatch, run_module, lambda: simulate(case, rom, 20.0, target, SHORT, progress=False), 4)
    partial = target.with_name(target.name + ".partial")
    pristine = partial.read_bytes()
    shutil.copyfile(_flip_in(partial, "time_s"), partial)
    with pytest.raises(NlromInputError, match="dataset time_s: checksum mismatch.*--force"):
        simulate(case, rom, 20.0, target, SHORT, resume=True, progress=False)
    partial.write_bytes(pristine)
    with h5py.File(partial, "a") as f:  # a partial of result format 4 is not continued
        f.attrs["format_version"] = 4
    with pytest.raises(NlromInputError, match="result format 4.*--force"):
        simulate(case, rom, 20.0, target, SHORT, resume=True, progress=False)
    partial.write_bytes(pristine)
    simulate(case, rom, 20.0, target, SHORT, resume=True, progress=False)
    with h5py.File(target) as a, h5py.File(good_result) as b:
        for name in ("dte_m", "time_s", "contact_force_N", "impact_time_s", "chunk_end_record"):
            assert np.array_equal(a[name][()], b[name][()]), name


def test_verify_refuses_what_is_no_nlrom_file(tmp_path, capsys):
    text = tmp_path / "text.h5"
    text.write_text("not hdf5\n")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = np.arange(3.0)
    for path, needle in (
        (tmp_path, "a folder"),
        (tmp_path / "missing.h5", "no such file"),
        (text, "not a readable HDF5 file"),
        (foreign, "not an nlrom run result, ROM or sweep catalogue"),
    ):
        code, out, err = run_cli(capsys, "verify", path)
        assert code == 2 and one_line(err) and needle in err and out == "", (path, err)


def test_without_posix_file_locks_a_run_is_refused_with_one_line(tmp_path, monkeypatch):
    """Where fcntl is missing (Windows) the run code still imports and a run is refused before
    any file is made, naming what is needed."""
    import builtins

    from nlrom.dynamics.lock import output_lock

    real_import = builtins.__import__

    def no_fcntl(name, *args, **kwargs):
        if name == "fcntl":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_fcntl)
    with pytest.raises(NlromInputError, match="POSIX file locks.*allowed: Linux or macOS"):
        with output_lock(tmp_path / "run.h5"):
            pass
    assert list(tmp_path.iterdir()) == []
