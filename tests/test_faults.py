"""Fault injection: bad input and damaged files give their exit code and one line, never a
traceback; a good result that existed before is byte-identical afterwards; damage to a result,
ROM or mesh cache is detected."""

import dataclasses
import math
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from nlrom.case import NlromInputError, load_case
from nlrom.cli import main
from nlrom.dynamics.run import Manoeuvre, simulate
from nlrom.mesh import body_meshes
from nlrom.mesh.io import load_cache
from nlrom.reduction.rom import load_rom, save_rom

from conftest import CASES, killed_run, make_unstable

DATA = Path(__file__).parent / "data"


def run_cli(capsys, *argv):
    """Exit code and stderr of ``nlrom argv``."""
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    return code, err


def one_line(err: str) -> bool:
    lines = [line for line in err.strip().splitlines() if line.strip()]
    return len(lines) == 1 and "Traceback" not in err


@pytest.fixture(scope="module")
def demo_rom():
    return load_case(CASES / "demo.toml"), load_rom(DATA / "demo_rom_8.h5")


@pytest.fixture(scope="module")
def good_result(demo_rom, tmp_path_factory):
    """A finished short run (three pinion revolutions of the demo pair)."""
    case, rom = demo_rom
    path = tmp_path_factory.mktemp("good") / "run.h5"
    simulate(case, rom, 20.0, path, Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15), progress=False)
    return path


def copy(path: Path, folder: Path, name: str | None = None) -> Path:
    target = folder / (name or path.name)
    shutil.copyfile(path, target)
    return target


def test_bad_case_files_exit_2_with_one_line(tmp_path, capsys):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    escape = tmp_path / "escape.toml"
    escape.write_text((CASES / "demo.toml").read_text().replace('name = "demo"', 'name = "../../x"'))
    for path, needle in ((binary, "UTF-8"), (escape, "[case] name")):
        code, err = run_cli(capsys, "geometry", path)
        assert code == 2 and one_line(err) and needle in err
    absolute = tmp_path / "absolute.toml"
    absolute.write_text((CASES / "demo.toml").read_text().replace('name = "demo"', 'name = "/tmp/x"'))
    code, err = run_cli(capsys, "mesh", absolute, "--mesh-dir", tmp_path)
    assert code == 2 and one_line(err) and not (Path("/tmp/x")).exists()


def test_bad_sweep_files_and_catalogues_exit_2(tmp_path, capsys):
    binary = tmp_path / "sweep.toml"
    binary.write_bytes(b"\xff\xfe\x00binary")
    code, err = run_cli(capsys, "sweep", binary, "--dry-run")
    assert code == 2 and one_line(err) and "UTF-8" in err
    folder = tmp_path / "sweep_out"
    folder.mkdir()
    (folder / "catalogue.h5").write_bytes(b"\x89HDF\r\n\x1a\n truncated")
    code, err = run_cli(capsys, "sweep-report", folder)
    assert code == 2 and one_line(err) and "catalogue" in err


def test_run_output_that_cannot_be_written_is_refused_before_any_work(tmp_path, capsys):
    code, err = run_cli(capsys, "run", CASES / "demo.toml", "-o", tmp_path, "--quiet", "--mesh-dir", tmp_path / "m")
    assert code == 2 and one_line(err) and "folder" in err
    assert not (tmp_path / "m").exists()  # refused before meshing


def test_a_3d_case_is_refused_where_only_2d_is_built(tmp_path, capsys):
    """No silent fallback: what the 3D NL-ROM does not take yet (hubs on bearings) is refused by
    reduce, run and campbell before any work, never reduced or run as if it were 2D."""
    case = tmp_path / "demo3d.toml"
    text = (CASES / "demo.toml").read_text().replace("dim = 2", "dim = 3")
    case.write_text(text.replace("[rom]\n", '[rom]\nhub = "bearing"\n'))
    for verb in (("reduce",), ("run", "--quiet"), ("campbell",)):
        code, err = run_cli(capsys, verb[0], case, *verb[1:], "--mesh-dir", tmp_path)
        assert code == 2 and one_line(err) and "hub" in err and "dim = 3" in err, (verb, err)
    assert not list(tmp_path.glob("demo/rom_*.h5")) and not list(tmp_path.glob("demo/*.msh"))


def test_bad_values_are_refused(tmp_path, capsys):
    demo = CASES / "demo.toml"
    for argv, needle in (
        (("stiffness", demo, "--torque", "nan"), "--torque"),
        (("stiffness", demo, "--positions", "0"), "--positions"),
        (("modes", demo, "--body", "gear", "--count", "100000", "--mesh-dir", tmp_path), "--count"),
        (("mesh", demo, "--format", "xyz", "--mesh-dir", tmp_path / "xyz"), "--format"),
    ):
        code, err = run_cli(capsys, *argv)
        assert code == 2 and one_line(err) and needle in err, (argv, err)
    assert not (tmp_path / "xyz" / "demo").exists() or not list((tmp_path / "xyz" / "demo").iterdir())


def test_a_mesh_that_would_exhaust_the_memory_is_refused_before_meshing(tmp_path, capsys):
    code, err = run_cli(capsys, "--max-memory-GiB", "0.001", "mesh", CASES / "demo.toml", "--mesh-dir", tmp_path)
    assert code == 2 and one_line(err) and "GiB" in err and "flank_element_size_mm" in err
    assert not (tmp_path / "demo").exists() or not list((tmp_path / "demo").iterdir())


def test_run_torque_outside_the_rom_table_is_refused(demo_rom, tmp_path):
    case, rom = demo_rom
    for torque in (5.0, float("nan"), 100.0):
        with pytest.raises(NlromInputError, match="torque"):
            simulate(case, rom, torque, tmp_path / "run.h5", Manoeuvre(100.0, 110.0, 0.05), progress=False)
    assert not list(tmp_path.iterdir())


def test_a_good_result_is_never_destroyed(demo_rom, good_result, tmp_path, monkeypatch):
    case, rom = demo_rom
    target = copy(good_result, tmp_path)
    before = target.read_bytes()
    manoeuvre = Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15)
    with pytest.raises(NlromInputError, match="--force"):  # a plain run
        simulate(case, rom, 20.0, target, manoeuvre, progress=False)
    with pytest.raises(NlromInputError, match="nothing|no partial"):  # --resume with no partial
        simulate(case, rom, 20.0, target, manoeuvre, resume=True, progress=False)
    assert target.read_bytes() == before
    import nlrom.dynamics.run as run_module

    def dying(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "integrate", dying)  # --force whose rerun dies: the good file stays
    with pytest.raises(KeyboardInterrupt):
        simulate(case, rom, 20.0, target, manoeuvre, force=True, progress=False)
    assert target.read_bytes() == before
    partial = target.with_name(target.name + ".partial")
    assert partial.exists()
    other = tmp_path / "other.h5"
    partial.rename(other.with_name(other.name + ".partial"))
    with pytest.raises(NlromInputError, match="--resume"):  # a partial is not thrown away without --force
        simulate(case, rom, 20.0, other, manoeuvre, progress=False)
    assert other.with_name(other.name + ".partial").exists()


def test_resume_refuses_a_partial_of_another_run(demo_rom, tmp_path, monkeypatch):
    case, rom = demo_rom
    import nlrom.dynamics.run as run_module

    manoeuvre = Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15)
    target = tmp_path / "run.h5"
    killed_run(monkeypatch, run_module, lambda: simulate(case, rom, 20.0, target, manoeuvre, progress=False), 4)
    longer = Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.5)
    other = dataclasses.replace(case, dynamics=dataclasses.replace(case.dynamics, mesh_damping_ratio=0.05))
    for kwargs, needle in (
        ({"torque": 60.0}, "torque"),
        ({"manoeuvre": longer}, "manoeuvre"),
        ({"case": other}, "case_hash"),
    ):
        args = {"case": case, "torque": 20.0, "manoeuvre": manoeuvre} | kwargs
        with pytest.raises(NlromInputError, match=needle):
            simulate(args["case"], rom, args["torque"], target, args["manoeuvre"], resume=True, progress=False)
    partial = target.with_name(target.name + ".partial")  # a truncated partial: one line, not a traceback
    partial.write_bytes(partial.read_bytes()[:2048])
    with pytest.raises(NlromInputError, match="unreadable"):
        simulate(case, rom, 20.0, target, manoeuvre, resume=True, progress=False)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_resume_after_a_kill_at_a_random_chunk_is_bit_identical(demo_rom, good_result, tmp_path, monkeypatch, seed):
    case, rom = demo_rom
    import nlrom.dynamics.run as run_module

    manoeuvre = Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15)
    target = tmp_path / "run.h5"
    kill_at = int(np.random.default_rng(seed).integers(1, 6))
    killed_run(monkeypatch, run_module, lambda: simulate(case, rom, 20.0, target, manoeuvre, progress=False), kill_at)
    simulate(case, rom, 20.0, target, manoeuvre, resume=True, progress=False)
    with h5py.File(good_result) as a, h5py.File(target) as b:
        for name in ("dte_m", "contact_force_N", "contact_closed", "impact_time_s"):
            assert np.array_equal(a[name][()], b[name][()]), name


def _flip(path: Path, offsets, count: int = 4096) -> None:
    data = bytearray(path.read_bytes())
    for offset in offsets:
        start = int(offset * len(data))
        for k in range(start, min(start + count, len(data))):
            data[k] ^= 0xFF
    path.write_bytes(bytes(data))


def _data_offsets(path: Path, dataset: str) -> list[float]:
    """Relative offsets inside the stored chunks of ``dataset`` (its data, not the metadata)."""
    with h5py.File(path) as f:
        ds = f[dataset]
        size = path.stat().st_size
        offsets = []
        for i in range(min(ds.id.get_num_chunks(), 3)):
            info = ds.id.get_chunk_info(i)
            offsets.append((info.byte_offset + info.size // 3) / size)
    return offsets


def test_damaged_result_files_are_refused_with_one_line(good_result, tmp_path, capsys):
    damaged = copy(good_result, tmp_path, "flipped.h5")
    _flip(damaged, _data_offsets(damaged, "dte_m")[:1], count=64)
    truncated = copy(good_result, tmp_path, "truncated.h5")
    truncated.write_bytes(good_result.read_bytes()[: good_result.stat().st_size // 3])
    empty = tmp_path / "empty.h5"
    empty.write_bytes(b"")
    text = tmp_path / "text.h5"
    text.write_text("not hdf5\n")
    missing = copy(good_result, tmp_path, "missing.h5")
    with h5py.File(missing, "a") as f:
        del f["dte_m"]
    for path in (damaged, truncated, empty, text, missing):
        code, err = run_cli(capsys, "report", path, "--json")
        assert code == 2 and one_line(err) and str(path) in err, (path, err)


def test_a_run_shorter_than_a_gear_revolution_is_refused(demo_rom, tmp_path, capsys):
    case, rom = demo_rom
    path = simulate(
        case, rom, 20.0, tmp_path / "short.h5", Manoeuvre(900 * math.pi / 30, 900 * math.pi / 30, 0.01), progress=False
    )
    code, err = run_cli(capsys, "report", path, "--json")
    assert code == 2 and one_line(err) and "gear revolution" in err


def test_damage_to_a_cached_rom_or_mesh_is_detected_and_rebuilt(tmp_path, caplog):
    rom = load_rom(DATA / "demo_rom_8.h5")
    path = save_rom(rom, tmp_path / "rom.h5")
    for dataset in ("pinion/stiffness", "gear/mass", "slot_load"):
        damaged = copy(path, tmp_path, "damaged_rom.h5")
        _flip(damaged, _data_offsets(damaged, dataset)[:1], count=64)
        with caplog.at_level("WARNING", logger="nlrom"):
            assert load_rom(damaged) is None, dataset
    _flip(path, [0.5], count=256)
    with caplog.at_level("WARNING", logger="nlrom"):
        assert load_rom(path) is None
    assert "damaged" in caplog.text
    case = load_case(CASES / "demo.toml")
    body_meshes(case, 2, tmp_path)
    cache = tmp_path / "demo" / "pinion_2d.npz"
    for offset in (0.3, 0.6, 0.9):
        damaged = copy(cache, tmp_path, f"damaged_{offset}.npz")
        _flip(damaged, [offset], count=64)
        assert load_cache(damaged, "any") is None
    truncated = copy(cache, tmp_path, "truncated.npz")
    truncated.write_bytes(cache.read_bytes()[:1000])
    assert load_cache(truncated, "any") is None
    shutil.copyfile(truncated, cache)  # a damaged cache in place is rebuilt, not an error
    assert len(body_meshes(case, 2, tmp_path)["pinion"].body.nodes) > 0


def test_a_diverged_run_exits_3_and_its_resume_is_refused_with_advice(demo_rom, tmp_path, monkeypatch, capsys):
    case, rom = demo_rom
    import nlrom.dynamics.run as run_module
    import nlrom.reduction.rom as rom_module

    make_unstable(monkeypatch, run_module)

    monkeypatch.setattr(rom_module, "reduced_model", lambda *a, **k: (rom, True))
    target = tmp_path / "bad.h5"
    code, err = run_cli(capsys, "run", CASES / "demo.toml", "--torque", "20", "-o", target, "--quiet")
    assert code == 3 and one_line(err) and "diverged at t =" in err and "[dynamics]" in err
    with pytest.raises(NlromInputError, match="diverged"):
        simulate(case, rom, 20.0, target, resume=True, progress=False)


def test_an_internal_error_is_one_line_without_debug(tmp_path, capsys, monkeypatch):
    import nlrom.cli as cli

    def broken(args):
        raise ZeroDivisionError("boom")

    parser = cli.build_parser()
    parser._subparsers._group_actions[0].choices["geometry"].set_defaults(run=broken)
    monkeypatch.setattr(cli, "build_parser", lambda: parser)
    code, err = run_cli(capsys, "geometry", CASES / "demo.toml")
    assert code == 1 and one_line(err) and "ZeroDivisionError" in err and "--debug" in err
    with pytest.raises(ZeroDivisionError):
        main(["--debug", "geometry", str(CASES / "demo.toml")])
