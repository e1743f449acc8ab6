"""Fault injection: bad input and damaged files give their exit code and one line, never a
traceback; a good result that existed before is byte-identical afterwards; damage to a result,
ROM or mesh cache is detected."""

import dataclasses
import math
import os
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.cli import main
from nlrom.dynamics.run import Manoeuvre, simulate
from nlrom.geometry import pair_geometry
from nlrom.mesh import body_meshes
from nlrom.io.mesh import load_cache
from nlrom.post.dte import report
from nlrom.reduction.rom import load_rom, save_rom

from conftest import CASES, DATA, killed_run, make_unstable, one_line


def run_cli(capsys, *argv):
    """Exit code and stderr of ``nlrom argv``."""
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    return code, err


@pytest.fixture(scope="module")
def good_result(frozen_demo_rom, tmp_path_factory):
    """A finished short run (three pinion revolutions of the demo pair)."""
    case, rom = frozen_demo_rom
    path = tmp_path_factory.mktemp("good") / "run.h5"
    simulate(case, rom, 20.0, path, Manoeuvre(900 * math.pi / 30, 1000 * math.pi / 30, 0.15), progress=False)
    return path


def copy(path: Path, folder: Path, name: str | None = None) -> Path:
    target = folder / (name or path.name)
    shutil.copyfile(path, target)
    return target


def _demo_case(folder: Path, name: str, *edits: tuple[str, str]) -> Path:
    """The demo case with ``edits`` (old, new) applied, written to ``folder / name``."""
    text = (CASES / "demo.toml").read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = folder / name
    path.write_text(text)
    return path


def test_bad_case_files_exit_2_with_one_line(tmp_path, capsys):
    """A binary file and case names that would put meshes outside the mesh folder are refused;
    the folders they name (inside this test's tmp_path) are never created."""
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    code, err = run_cli(capsys, "geometry", binary)
    assert code == 2 and one_line(err) and "UTF-8" in err
    mesh_dir = tmp_path / "a" / "b"  # meshes/<name>: "../../escaped" would be tmp_path / "escaped"
    for name, escaped in (("../../escaped", tmp_path / "escaped"), (str(tmp_path / "absolute"), tmp_path / "absolute")):
        case = _demo_case(tmp_path, "escape.toml", ('name = "demo"', f'name = "{name}"'))
        code, err = run_cli(capsys, "mesh", case, "--mesh-dir", mesh_dir)
        assert code == 2 and one_line(err) and "[case] name" in err, err
        assert not escaped.exists()
    assert not (tmp_path / "a").exists()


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


def test_run_torque_outside_the_rom_table_is_refused(frozen_demo_rom, tmp_path):
    case, rom = frozen_demo_rom
    for torque in (5.0, float("nan"), 100.0):
        with pytest.raises(NlromInputError, match="torque"):
            simulate(case, rom, torque, tmp_path / "run.h5", Manoeuvre(100.0, 110.0, 0.05), progress=False)
    assert not list(tmp_path.iterdir())


def test_a_good_result_is_never_destroyed(frozen_demo_rom, good_result, tmp_path, monkeypatch):
    case, rom = frozen_demo_rom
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


def test_resume_refuses_a_partial_of_another_run(frozen_demo_rom, tmp_path, monkeypatch):
    case, rom = frozen_demo_rom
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
def test_resume_after_a_kill_at_a_random_chunk_is_bit_identical(
    frozen_demo_rom, good_result, tmp_path, monkeypatch, seed
):
    case, rom = frozen_demo_rom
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


def test_a_run_shorter_than_a_gear_revolution_is_refused(frozen_demo_rom, tmp_path, capsys):
    case, rom = frozen_demo_rom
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


def test_a_diverged_run_exits_3_and_its_resume_is_refused_with_advice(frozen_demo_rom, tmp_path, monkeypatch, capsys):
    case, rom = frozen_demo_rom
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


def test_option_torques_outside_the_case_keys_range_are_refused(tmp_path, capsys):
    """``--torque`` has the range of the case key ``[contact] torques_Nm``, (0, 1e6] N m, checked
    as the options are read (``stiffness --torque 1e9`` ran and printed an STE of 240 m)."""
    demo = CASES / "demo.toml"
    for verb in ("stiffness", "run", "campbell", "lumped"):
        code, err = run_cli(
            capsys, verb, demo, "--torque", "1e9", *(() if verb == "lumped" else ("--mesh-dir", tmp_path))
        )
        assert code == 2 and one_line(err), (verb, err)
        assert "--torque: 1e9: allowed: a number 0 < value <= 1e+06 (N m)" in err, (verb, err)
    assert not list(tmp_path.iterdir())


def test_a_manoeuvre_too_short_to_report_is_refused_before_any_work(frozen_demo_rom, tmp_path, capsys):
    """A run shorter than one gear revolution (``duration_s = 1e-6``: an internal error and a
    partial; 5 to 6 rpm in 0.5 s: a result that ``report`` refused) is refused before the ROM is
    built, naming the key, its value and the shortest duration at the case's speeds; that bound is
    the real one: a run of that duration gives a report of one gear revolution."""
    for edits, needle in (
        ((("duration_s = 0.5", "duration_s = 1e-6"),), "duration_s = 1e-06: the pinion turns 4.17e-05 revolutions"),
        (
            (("speed_start_rpm = 1000.0", "speed_start_rpm = 5.0"), ("speed_end_rpm = 4000.0", "speed_end_rpm = 6.0")),
            "duration_s = 0.5: the pinion turns 0.0458 revolutions at 5-6 rpm",
        ),
    ):
        case = _demo_case(tmp_path, "short.toml", *edits)
        out = tmp_path / "out" / "run.h5"
        code, err = run_cli(capsys, "run", case, "-o", out, "--quiet", "--mesh-dir", tmp_path / "m")
        assert code == 2 and one_line(err) and "[manoeuvre] " + needle in err, err
        assert "less than one gear revolution (1.5 pinion revolutions)" in err
        assert not (tmp_path / "m").exists() and not (tmp_path / "out").exists()  # no ROM, no partial
    assert "allowed: duration_s >= 16.37 s at these speeds" in err  # 1.5 revolutions at 5.5 rpm: 16.36 s
    case, rom = frozen_demo_rom
    at_bound = dataclasses.replace(case, manoeuvre=dataclasses.replace(case.manoeuvre, duration=0.03601))
    summary = report(simulate(at_bound, rom, 20.0, tmp_path / "bound.h5", progress=False)).summary()
    assert summary["gear_revolutions"] == 1  # 1.5 pinion revolutions at 2500 rpm: 0.036 s, rounded up
    below = dataclasses.replace(case, manoeuvre=dataclasses.replace(case.manoeuvre, duration=0.036))
    with pytest.raises(NlromInputError, match=r"duration_s = 0.036: .* allowed: duration_s >= 0.03601 s"):
        simulate(below, rom, 20.0, tmp_path / "below.h5", progress=False)
    with pytest.raises(NlromInputError, match="less than one record"):  # the library's floor, any manoeuvre
        simulate(case, rom, 20.0, tmp_path / "tiny.h5", Manoeuvre(100.0, 100.0, 1e-6), progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bound.h5", "short.toml"]


def _blocked_outputs(tmp_path: Path) -> list[tuple[Path, str]]:
    """Output folders that cannot be written, each with the reason the refusal gives: one below a
    regular file (cannot be created, whoever runs the test) and, unless the tests run as root
    (whom a mode does not stop), one in a folder of mode 0o500."""
    blocker = tmp_path / "blocker"
    blocker.write_text("a regular file\n")
    cases = [(blocker / "out", "is a file, not a folder")]
    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        cases.append((locked / "out", "is not writable"))
    return cases


@pytest.mark.parametrize("verb", ["report --png", "stiffness --png", "demo --output", "mesh --mesh-dir"])
def test_output_folders_that_cannot_be_written_are_refused_before_any_work(verb, good_result, tmp_path, capsys):
    """A folder for figures, results or meshes that cannot be written is refused with exit 2 and
    one line naming the option, the folder and why, before any work (``stiffness --png`` failed
    with an internal error after its 28-38 s LTCA): no mesh folder, no figure, no partial."""
    name, option = verb.split()
    first = {"report": [good_result], "stiffness": [CASES / "demo.toml"], "mesh": [CASES / "demo.toml"]}
    work = tmp_path / "work"  # where the verb would put its meshes when it got that far
    for folder, reason in _blocked_outputs(tmp_path):
        mesh_dir = [] if name in ("report", "mesh") else ["--mesh-dir", work]
        code, err = run_cli(capsys, name, *first.get(name, []), option, folder, *mesh_dir)
        assert code == 2 and one_line(err), err
        assert f"{option} {folder}: {folder.parent}" in err and reason in err and "allowed: " in err, err
        assert not folder.exists() and not work.exists()
    assert (tmp_path / "blocker").read_text() == "a regular file\n"
    assert good_result.exists() and not list(good_result.parent.glob("*.png"))


def test_a_centre_distance_too_large_is_named_with_its_range(tmp_path, capsys):
    """12.5 mm above the demo's zero-backlash 75 mm, the contact ratio is -1.35: the message
    names the centre distance and its range (it blamed the addendum factors); the range's ends
    are real: 76.99 mm meshes (contact ratio >= 1), 77 mm does not."""

    def with_centre_distance(a):
        return _demo_case(tmp_path, "a.toml", ("backlash_um = 100.0", f"backlash_um = 100.0\ncentre_distance_mm = {a}"))

    code, err = run_cli(capsys, "geometry", with_centre_distance(87.5))
    assert code == 2 and one_line(err) and "[pair] centre_distance_mm = 87.5: too large for these gears" in err
    assert "allowed: 75.0000 to 76.9980 mm" in err and "addendum" not in err
    assert pair_geometry(load_case(with_centre_distance(76.99))).transverse_contact_ratio >= 1.0
    code, err = run_cli(capsys, "geometry", with_centre_distance(77.0))
    assert code == 2 and one_line(err) and "centre_distance_mm = 77: too large" in err


def test_too_few_teeth_are_named_with_the_fewest_that_fit(tmp_path, capsys):
    """5 pinion teeth with the default hub and rim: the message names the tooth count, the
    defaults it met and the fewest teeth that fit (it named only hub and rim diameters the user
    never set); 18 teeth fit those defaults, 17 do not."""

    def with_teeth(z):
        return _demo_case(
            tmp_path,
            "z.toml",
            ("teeth = 20", f"teeth = {z}"),
            ("hub_diameter_mm = 26.0\n", ""),
            ("rim_thickness_mm = 7.5\n", ""),
        )

    code, err = run_cli(capsys, "geometry", with_teeth(5))
    assert code == 2 and one_line(err) and "[pinion] teeth = 5: the root diameter 7.500 mm" in err, err
    assert "(default: 1.6 x bore_diameter_mm)" in err and "(default: 3 x module_mm)" in err
    assert "allowed: teeth >= 18" in err
    assert load_case(with_teeth(18)).pinion.teeth == 18
    with pytest.raises(
        NlromInputError, match="hub_diameter_mm = 25.6 \\(default: 1.6 x bore_diameter_mm\\).*teeth >= 18"
    ):
        load_case(with_teeth(17))
