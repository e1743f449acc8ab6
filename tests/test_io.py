"""The file formats' readers (nlrom/io/): each reads the versions it can and refuses the others
with one line and exit 2.

The frozen run results tests/data/demo_run_format{3,4,5,6}.h5 were written by the nlrom commits
at which each result format was current, each with that version's own ``report --json`` beside
it (tests/data/README_run_formats.md): today's reader must give the same metrics from each.
"""

import json
import math
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

import nlrom
from nlrom.cli import main
from nlrom.errors import NlromInputError
from nlrom.io.catalogue import CATALOGUE_FORMAT_VERSION, read_catalogue, write_catalogue_files
from nlrom.io.lumped import open_lumped_result, write_lumped_result
from nlrom.io.result import RESULT_FORMAT_VERSION, open_result
from nlrom.io.rom import load_rom, read_rom

DATA = Path(__file__).resolve().parent / "data"
FORMATS = (3, 4, 5, 6)
#: the report's keys every format's own report gave
COMMON = ("peak_mean_dte_um", "speed_at_peak_rpm", "peak_p2p_dte_um", "peak_rms_dte_um", "peak_mean_dte_urad")
COUNTS = ("contact_loss_steps", "impacts", "mesh_cycles", "gear_revolutions")


def _frozen(version: int) -> Path:
    return DATA / f"demo_run_format{version}.h5"


def _cli(capsys, *args):
    """(exit code, stdout, stderr) of the ``nlrom`` verb ``args``, run in this process."""
    capsys.readouterr()
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("version", FORMATS)
def test_each_frozen_format_gives_the_report_its_own_version_gave(version):
    result = open_result(_frozen(version))
    assert result.format_version == version
    own = json.loads((DATA / f"demo_run_format{version}_report.json").read_text())
    today = nlrom.report(_frozen(version)).summary()
    for key in COMMON:
        assert today[key] == pytest.approx(own[key], rel=1e-12), key
    for key in COUNTS:
        assert today[key] == own[key], key
    chunk_end = result.read("chunk_end_record")  # format 3: migrated from the steps
    assert len(chunk_end) > 0 and chunk_end[-1] == len(result.read("dte_m"))
    assert np.all(np.diff(chunk_end) > 0)


def test_tooth_loads_are_given_from_format_6_and_null_before(capsys):
    for version in FORMATS:
        code, out, err = _cli(capsys, "report", _frozen(version), "--json")
        assert code == 0, err
        keys = json.loads(out)
        if version < 6:
            assert keys["dynamic_factor"] is None and keys["tooth_load"] is None
        else:
            own = json.loads((DATA / "demo_run_format6_report.json").read_text())
            assert keys["dynamic_factor"]["peak_K_v"] == pytest.approx(own["dynamic_factor"]["peak_K_v"], rel=1e-12)


@pytest.mark.parametrize("version, words", [(2, "too old to read"), (RESULT_FORMAT_VERSION + 1, "newer nlrom")])
def test_a_result_of_a_format_it_cannot_read_is_refused_with_exit_2(tmp_path, capsys, version, words):
    path = shutil.copy(_frozen(6), tmp_path / "run.h5")
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = version
    with pytest.raises(NlromInputError, match=words):
        open_result(path)
    code, _, err = _cli(capsys, "report", path)
    assert code == 2 and f"result format {version}" in err and len(err.strip().splitlines()) == 1


def test_to_xarray_labels_the_records_and_gives_the_reports_dynamic_factor(capsys):
    """K_v = the largest drive-flank mesh force of each gear revolution over T / r_bp, computed
    here from the xarray Dataset, against the report's (nlrom.post.tooth_load)."""
    pytest.importorskip("xarray")
    path = _frozen(6)
    ds = open_result(path).to_xarray()
    assert ds.sizes["record"] == len(open_result(path).read("dte_m"))
    assert ds.dte_m.attrs["units"] == "m" and ds.contact_force_N.attrs["units"] == "N"
    assert ds.contact_force_N.dims == ("record", "slot") and ds.slot_roll_m.dims == ("mesh_position", "slot")
    assert np.all(np.diff(ds.time_s.values) > 0)
    assert "[case]" in ds.attrs["case_toml"]
    per_revolution = int(ds.attrs["gear_teeth"]) * int(ds.attrs["samples_per_mesh_cycle"])
    drive = ds.contact_force_N.isel(slot=slice(0, ds.sizes["slot"] // 2)).sum("slot").values
    revolutions = len(drive) // per_revolution
    k_v = drive[: revolutions * per_revolution].reshape(revolutions, per_revolution).max(axis=1)
    k_v /= ds.attrs["torque_Nm"] / ds.attrs["base_radius_pinion_m"]
    report = json.loads(_cli(capsys, "report", path, "--json")[1])
    assert k_v.max() == pytest.approx(report["dynamic_factor"]["peak_K_v"], rel=1e-6)  # float32 forces
    assert math.isclose(k_v.max(), 1.0, abs_tol=0.5)  # a slow ramp: near the static mesh force


def test_a_rom_of_another_format_is_refused_and_the_cache_rebuilds_it(tmp_path):
    rom = read_rom(DATA / "demo_rom_8.h5")
    assert rom.coupled_dofs > 0
    old = shutil.copy(DATA / "demo_rom_8.h5", tmp_path / "rom_8.h5")
    with h5py.File(old, "a") as f:
        f.attrs["format_version"] = 6
    with pytest.raises(NlromInputError, match="ROM format 6; this nlrom reads ROM format 7 only"):
        read_rom(old)
    assert load_rom(old, rom.inputs_hash) is None  # the cache rebuilds it from the case
    assert load_rom(DATA / "demo_rom_8.h5", rom.inputs_hash) is not None


def test_lumped_results_and_catalogues_of_other_formats_are_refused(tmp_path):
    path = write_lumped_result(tmp_path / "p.h5", {"study": "lumped-runup", "wall_s": 1.0}, {"speed_bins_rpm": [1.0]})
    assert open_lumped_result(path).read("speed_bins_rpm").tolist() == [1.0]
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = 2
    with pytest.raises(NlromInputError, match="lumped result format 2"):
        open_lumped_result(path)
    rows = [{"index": 0, "point": "a", "status": "done"}]
    write_catalogue_files(
        tmp_path, rows, ["index", "point", "status"], {"sweep": "s", "parameters": "[]", "headlines": "[]"}
    )
    catalogue = read_catalogue(tmp_path)
    assert catalogue.rows == rows and catalogue.attrs["format_version"] == CATALOGUE_FORMAT_VERSION
    with h5py.File(tmp_path / "catalogue.h5", "a") as f:
        del f.attrs["format_version"]  # format 1 as written before the attribute
    assert read_catalogue(tmp_path)[0] == rows
    with h5py.File(tmp_path / "catalogue.h5", "a") as f:
        f.attrs["format_version"] = CATALOGUE_FORMAT_VERSION + 1
    with pytest.raises(NlromInputError, match="newer nlrom"):
        read_catalogue(tmp_path)
