"""Sweeps on Dask (issue 8): sweep files and points, a 2x2 sweep of the demo case on a
LocalCluster, skipping of finished points, failing points, bit-identical reruns, catalogue,
lumped sweeps, figures, bad input."""

import csv
import json
import os

import h5py
import numpy as np
import pytest

from nlrom.case import load_case
from nlrom.cli import main
from nlrom.sweep import SweepError, expand_points, load_sweep, parse_sweep, run_sweep

from conftest import CASES, ROOT

DEMO_SWEEP = CASES / "sweeps" / "demo_torque_web.toml"
SHORT = """
[set]
"manoeuvre.speed_start_rpm" = 600.0
"manoeuvre.speed_end_rpm" = 800.0
"manoeuvre.duration_s" = 0.2
"""


def sweep_text(body: str, base: str = str(CASES / "demo.toml"), study: str = "run") -> str:
    return f'[sweep]\nbase = "{base}"\nstudy = "{study}"\n' + body


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def read_csv(folder):
    with open(folder / "catalogue.csv", newline="") as f:
        return list(csv.DictReader(f))


# ----------------------------------------------------------------------------- sweep files


def test_product_zip_ranges_and_implicit_torque_axis(tmp_path):
    spec = parse_sweep(
        sweep_text(
            SHORT
            + """
[parameters]
"pair.backlash_um" = {start = 50, stop = 150, num = 3}
gear.web_thickness_mm = [4.0, 6.0]
[zip]
"rom.auxiliary_nodes" = {start = 2, stop = 4, step = 2}
"contact.restitution_coefficient" = [0.5, 0.7]
"""
        ),
        str(tmp_path / "s.toml"),
    )
    assert spec.parameters == [
        "pair.backlash_um",
        "gear.web_thickness_mm",
        "rom.auxiliary_nodes",
        "contact.restitution_coefficient",
    ]
    points = expand_points(spec)
    assert len(points) == 3 * 2 * 2
    assert [p.values["pair.backlash_um"] for p in points[::4]] == [50.0, 100.0, 150.0]  # first axis slowest
    assert {(p.values["rom.auxiliary_nodes"], p.values["contact.restitution_coefficient"]) for p in points} == {
        (2, 0.5),
        (4, 0.7),
    }  # zipped, not crossed
    assert all(isinstance(p.values["rom.auxiliary_nodes"], int) and p.error is None for p in points)
    assert all(p.torque == 20.0 for p in points)  # the base case's one torque
    # several base torques (and no torque_Nm parameter) become an axis of their own
    base = tmp_path / "base.toml"
    base.write_text((CASES / "demo.toml").read_text().replace("torques_Nm = [20.0]\n", "torques_Nm = [20.0, 40.0]\n"))
    several = parse_sweep(
        sweep_text('[parameters]\n"pair.backlash_um" = [80.0, 90.0]\n', base=str(base)), str(tmp_path / "s.toml")
    )
    assert several.parameters == ["pair.backlash_um", "torque_Nm"]
    assert [p.torque for p in expand_points(several)] == [20.0, 40.0, 20.0, 40.0]
    listed = parse_sweep(
        sweep_text('[set]\n"manoeuvre.torques_Nm" = [30.0, 60.0]\n[parameters]\n"pair.backlash_um" = [80.0]\n'),
        str(tmp_path / "s.toml"),
    )
    assert [p.torque for p in expand_points(listed)] == [30.0, 60.0]
    assert all(p.case.manoeuvre.torques == (p.torque,) for p in expand_points(listed))


def test_a_torque_table_base_case_runs_its_table_and_refuses_a_torque_too(tmp_path):
    base = tmp_path / "table.toml"
    base.write_text(
        (CASES / "demo.toml")
        .read_text()
        .replace("torques_Nm = [20.0]\n", "time_table_s = [0.0, 0.5]\ntorque_table_Nm = [20.0, 40.0]\n")
    )
    spec = parse_sweep(
        sweep_text('[parameters]\n"pair.backlash_um" = [80.0, 90.0]\n', base=str(base)), str(tmp_path / "s.toml")
    )
    points = expand_points(spec)
    assert [p.error for p in points] == [None, None] and all(p.torque is None for p in points)
    assert all(p.case.manoeuvre.torque_table == (20.0, 40.0) for p in points)
    both = parse_sweep(sweep_text("[parameters]\ntorque_Nm = [30.0]\n", base=str(base)), str(tmp_path / "s.toml"))
    assert "torque_table_Nm" in expand_points(both)[0].error


def test_points_are_full_cases_whose_hash_survives_extending_the_sweep(tmp_path):
    def points(torques):
        path = write(
            tmp_path, sweep_text(SHORT + f'[parameters]\ntorque_Nm = {torques}\n"gear.web_thickness_mm" = [4.0, 8.0]\n')
        )
        return expand_points(load_sweep(path))

    small, large = points([15.0, 50.0]), points([15.0, 30.0, 50.0])
    assert {p.hash for p in small} < {p.hash for p in large}
    same_rom = {p.geometry for p in small if p.values["gear.web_thickness_mm"] == 4.0}
    assert len(same_rom) == 1 and len({p.geometry for p in small}) == 2  # shared preprocessing per geometry
    from nlrom.sweep.execute import plan

    written = plan(load_sweep(tmp_path / "s.toml"), tmp_path / "out")
    for p in written:
        again = load_case(p.case_file)  # the written point is a case of its own, equal to the point's
        assert again.inputs_hash == p.case.inputs_hash
        assert again.manoeuvre.torques == (p.torque,) and again.name == "demo"
        assert again.gear.web_thickness == pytest.approx(p.values["gear.web_thickness_mm"] * 1e-3)


BAD_SWEEPS = [
    (
        "unknown key",
        '[parameters]\n"gear.web_thicknes_mm" = [4.0]\n',
        ["gear.web_thicknes_mm", "unknown key", "web_thickness_mm"],
    ),
    ("unknown section", '[parameters]\n"gears.teeth" = [20]\n', ["gears.teeth", "unknown parameter", "torque_Nm"]),
    (
        "value of the wrong type",
        '[parameters]\n"gear.web_thickness_mm" = [4.0, "thick"]\n',
        ["[gear] web_thickness_mm = 'thick'", "must be a number", "(0, 2000]"],
    ),
    ("integer key", '[parameters]\n"pinion.teeth" = [20, 20.5]\n', ["[pinion] teeth = 20.5", "integer", "[5, 2000]"]),
    (
        "malformed range",
        '[parameters]\n"pair.backlash_um" = {start = 50, stop = 10, num = 3}\n',
        ["pair.backlash_um", "start <= stop", "allowed"],
    ),
    ("empty list", "[parameters]\ntorque_Nm = []\n", ["torque_Nm = []", "non-empty list"]),
    (
        "zip of unequal lengths",
        '[zip]\ntorque_Nm = [10.0, 20.0]\n"pair.backlash_um" = [50.0]\n',
        ["[zip]", "equal lengths", "torque_Nm: 2", "pair.backlash_um: 1"],
    ),
    (
        "key given twice",
        SHORT + '[parameters]\n"manoeuvre.duration_s" = [0.1, 0.2]\n',
        ["manoeuvre.duration_s", "already given in [set]"],
    ),
    ("unknown study", "[parameters]\ntorque_Nm = [10.0]\n", ["study = 'walk'", "unknown study", "'run'"]),
    ("nothing varied", SHORT, ["nothing to vary"]),
]


@pytest.mark.parametrize("label, body, fragments", BAD_SWEEPS, ids=[b[0] for b in BAD_SWEEPS])
def test_bad_sweep_files_exit_2_naming_key_value_and_range(label, body, fragments, tmp_path, capsys):
    text = sweep_text(body, study="walk" if label == "unknown study" else "run")
    with pytest.raises(SweepError):
        parse_sweep(text, str(tmp_path / "s.toml"))
    path = write(tmp_path, text)
    assert main(["sweep", str(path), "-o", str(tmp_path / "out"), "--no-dashboard"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("nlrom sweep: error: ") and len(err.splitlines()) == 1
    for fragment in fragments:
        assert fragment in err
    assert not (tmp_path / "out").exists()


def test_bad_scheduler_address_and_missing_base_exit_2(tmp_path, capsys):
    path = write(tmp_path, sweep_text("[parameters]\ntorque_Nm = [10.0]\n"))
    assert main(["sweep", str(path), "--scheduler", "localhost:8786"]) == 2
    assert "tcp://HOST:PORT" in capsys.readouterr().err
    missing = write(tmp_path, sweep_text("[parameters]\ntorque_Nm = [10.0]\n", base="nowhere.toml"), "m.toml")
    assert main(["sweep", str(missing)]) == 2
    assert "nowhere.toml" in capsys.readouterr().err
    assert main(["sweep-report", str(tmp_path)]) == 2
    assert "no catalogue.h5" in capsys.readouterr().err


# ----------------------------------------------------------------------------- the 2x2 demo sweep


@pytest.fixture(scope="module")
def demo_sweep(tmp_path_factory):
    """The shipped 2x2 example (torque x gear web thickness) on the default LocalCluster."""
    output = tmp_path_factory.mktemp("sweep") / "demo_torque_web"
    rc = main(["sweep", str(DEMO_SWEEP), "-o", str(output), "--no-dashboard", "--quiet", "--json"])
    return output, rc


def test_2x2_demo_sweep_writes_four_results_and_the_catalogue_then_does_no_work(demo_sweep, capsys):
    output, rc = demo_sweep
    assert rc == 0
    rows = read_csv(output)
    assert len(rows) == 4 and all(r["status"] == "done" and r["error"] == "" for r in rows)
    results = sorted((output / "results").glob("*.h5"))
    assert len(results) == 4 and not list((output / "results").glob("*.partial"))
    assert {(float(r["torque_Nm"]), float(r["gear.web_thickness_mm"])) for r in rows} == {
        (15.0, 4.0),
        (15.0, 8.0),
        (50.0, 4.0),
        (50.0, 8.0),
    }
    for r in rows:
        assert float(r["peak_mean_dte_um"]) > 0 and float(r["peak_p2p_dte_um"]) > 0
        assert 600 <= float(r["speed_at_peak_rpm"]) <= 800 and float(r["wall_s"]) > 0
        assert r["impacts"] != "" and r["contact_loss_steps"] != ""
        with h5py.File(output / r["result_file"]) as f:
            assert f.attrs["torque_Nm"] == float(r["torque_Nm"]) and f.attrs["status"] == "complete"
    assert len(list((output / "preprocessing").iterdir())) == 2  # one ROM per geometry
    with h5py.File(output / "catalogue.h5") as f:
        assert list(f["status"].asstr()[()]) == ["done"] * 4
        assert np.allclose(f["peak_mean_dte_um"][()], [float(r["peak_mean_dte_um"]) for r in rows], rtol=1e-15)
        assert json.loads(f.attrs["parameters"]) == ["torque_Nm", "gear.web_thickness_mm"]
    stamps = {p: p.stat().st_mtime_ns for p in results + sorted((output / "points").glob("*.toml"))}
    capsys.readouterr()
    assert main(["sweep", str(DEMO_SWEEP), "-o", str(output), "--no-dashboard", "--quiet", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["ran"] == 0 and again["skipped"] == 4 and again["done"] == 4 and again["dashboard"] is None
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps


def test_a_point_alone_with_nlrom_run_is_bitwise_identical(demo_sweep, tmp_path):
    output, _ = demo_sweep
    row = [r for r in read_csv(output) if r["torque_Nm"] == "50.0" and r["gear.web_thickness_mm"] == "8.0"][0]
    alone = tmp_path / "alone.h5"
    assert (
        main(
            [
                "run",
                str(output / row["case_file"]),
                "--mesh-dir",
                str(output / "preprocessing" / row["geometry"]),
                "-o",
                str(alone),
                "--quiet",
            ]
        )
        == 0
    )
    with h5py.File(output / row["result_file"]) as a, h5py.File(alone) as b:
        names = [k for k in a if isinstance(a[k], h5py.Dataset)]
        assert "dte_m" in names and "contact_force_N" in names
        for name in names:
            assert a[name].dtype == b[name].dtype and np.array_equal(a[name][()], b[name][()]), name
        for key in ("case_hash", "rom_hash", "torque_Nm", "total_steps", "contact_loss_steps"):
            assert a.attrs[key] == b.attrs[key]


def test_sweep_report_draws_headlines_and_the_spectrogram_grid(demo_sweep, tmp_path, capsys):
    output, _ = demo_sweep
    assert main(["sweep-report", str(output), "--png", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["done"] == 4 and out["parameters"] == ["torque_Nm", "gear.web_thickness_mm"]
    names = sorted(os.path.basename(p) for p in out["figures"])
    assert names == ["demo_torque_web_headlines.png", "demo_torque_web_spectrograms.png"]
    assert all(os.path.getsize(p) > 20000 for p in out["figures"])


# ----------------------------------------------------------------------------- failing points


@pytest.fixture(scope="module")
def cluster():
    """A small running cluster that the remaining tests reach by address, like a remote one."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_an_invalid_point_fails_alone_with_its_message_in_the_catalogue(demo_sweep, cluster, tmp_path, capsys):
    sweep_output, _ = demo_sweep
    geometry = [r for r in read_csv(sweep_output) if r["gear.web_thickness_mm"] == "4.0"][0]["geometry"]
    path = write(tmp_path, sweep_text(SHORT + '[parameters]\n"gear.web_thickness_mm" = [4.0, 12.0]\n'))
    output = tmp_path / "out"
    rc = main(
        [
            "sweep",
            str(path),
            "-o",
            str(output),
            "--scheduler",
            cluster.scheduler_address,
            "--quiet",
            "--mesh-dir",
            str(sweep_output / "preprocessing" / geometry),
        ]
    )  # the demo ROM is copied from there
    assert rc == 1
    text = capsys.readouterr().out
    assert "1 of 2 points done" in text and "failed: point 1 (gear.web_thickness_mm = 12)" in text
    done, failed = read_csv(output)
    assert done["status"] == "done" and (output / done["result_file"]).exists()
    assert failed["status"] == "failed" and failed["result_file"] == ""
    assert "web_thickness_mm = 12" in failed["error"] and "face_width_mm = 10" in failed["error"]
    assert (output / failed["case_file"]).exists()  # written out all the same, to be looked at


def test_a_diverged_run_is_a_failed_point_kept_and_not_retried(tmp_path, monkeypatch):
    import numba

    import nlrom.dynamics.run as run_module
    from nlrom.sweep.execute import plan, point_task
    from nlrom.sweep.runners import run_point

    spec = load_sweep(write(tmp_path, sweep_text(SHORT + "[parameters]\ntorque_Nm = [10.0]\n")))
    output = tmp_path / "out"
    point = plan(spec, output)[0]
    numba_threads = os.environ.get("NUMBA_NUM_THREADS")

    def diverging(*args, **kwargs):
        raise run_module.RunDiverged("the run diverged at t = 0.0400 s, 1500 rpm (DTE not finite)")

    monkeypatch.setattr(run_module, "simulate", diverging)
    monkeypatch.setattr("nlrom.reduction.rom.reduced_model", lambda *a, **k: (None, True))
    record = run_point(point_task(spec, point, output, topic=None))
    assert record["status"] == "failed" and "diverged at t = 0.0400 s" in record["error"]
    saved = json.loads((output / "results" / f"{point.hash}.failed.json").read_text())
    assert saved["error"] == record["error"]
    outcome = run_sweep(spec, output, progress=False)  # failed before: reported, not run again, no cluster
    assert outcome.ran == 0 and outcome.dashboard is None
    assert outcome.rows[0]["status"] == "failed" and "diverged" in outcome.rows[0]["error"]
    # a task run in this process leaves its environment and numba as they were: a changed
    # NUMBA_NUM_THREADS after numba's threads started makes numba's next compilation fail
    assert os.environ.get("NUMBA_NUM_THREADS") == numba_threads
    assert numba.njit(lambda x: x + 1)(1) == 2


# ----------------------------------------------------------------------------- lumped sweeps


def test_lumped_runup_sweep_catalogues_rms_peaks_equal_to_nlrom_lumped(cluster, tmp_path, capsys):
    body = """
[set]
"manoeuvre.speed_start_rpm" = 5000.0
"manoeuvre.speed_end_rpm" = 8000.0
[parameters]
"lumped.mesh_damping_ratio" = [0.03, 0.06]
"""
    path = write(tmp_path, sweep_text(body, base=str(CASES / "helical_backside.toml"), study="lumped-runup"))
    from distributed import Client

    with Client(cluster.scheduler_address) as client:
        outcome = run_sweep(load_sweep(path), tmp_path / "out", client=client, progress=False)
    assert outcome.ran == 2 and outcome.done == 2
    peaks = [r["peak_acceleration_rms_m_s2"] for r in outcome.rows]
    assert peaks[0] > peaks[1] > 0  # more mesh damping, lower resonance peak
    assert all(5000 <= r["speed_at_peak_acceleration_rpm"] <= 8000 for r in outcome.rows)
    capsys.readouterr()
    assert main(["lumped", str(tmp_path / "out" / outcome.rows[0]["case_file"]), "--study", "runup", "--json"]) == 0
    alone = json.loads(capsys.readouterr().out)
    assert (
        alone["peak_acceleration_rms_m_s2"] == peaks[0]
        and alone["peak_amplitude"] == outcome.rows[0]["peak_amplitude_um"]
    )
    assert main(["sweep-report", str(tmp_path / "out"), "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)["figures"]
    assert len(figures) == 2 and all(os.path.getsize(p) > 20000 for p in figures)


def test_readme_tells_how_to_use_an_existing_cluster():
    readme = (ROOT / "README.md").read_text()
    assert "nlrom sweep SWEEP.toml --scheduler tcp://HOST:8786" in readme
    assert "dask scheduler" in readme and "dask worker tcp://HOST:8786" in readme
