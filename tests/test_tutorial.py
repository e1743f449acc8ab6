"""docs/tutorial.md, run as its reader runs it: every ``$ nlrom`` line of the page, in a blank
folder, through tools/tutorial_images.py (which reads the commands from the page, so the page,
the script and this test run the same lines). Each must exit 0 and draw every picture the page
shows; the case files the page prints are the committed ones; and the numbers are held to what
the physics says they must be (closed-form contact ratio, the Campbell crossings where the
run's resonances are, the lumped mesh resonance, tip relief against the resonance)."""

import csv
import importlib.util
import json
import math
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _tool():
    spec = importlib.util.spec_from_file_location("tutorial_images", ROOT / "tools" / "tutorial_images.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


tutorial = _tool()


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """The tutorial's folder after all its commands, and what each printed."""
    out = tmp_path_factory.mktemp("tutorial")
    runs = tutorial.run_tutorial(out, echo=lambda line: None)
    return out, {run["command"]: run["stdout"] for run in runs}


def _json(out, *args):
    """``nlrom ARGS --json`` in the tutorial's folder, parsed."""
    done = subprocess.run(
        [tutorial.nlrom_executable(), *args, "--json"], cwd=out, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_page_runs_every_step():
    verbs = [command.split()[1] for command in tutorial.commands()]
    for verb in ("geometry", "mesh", "modes", "stiffness", "reduce", "campbell", "run", "report"):
        assert verb in verbs
    assert "lumped" in verbs and "sweep" in verbs and "sweep-report" in verbs
    assert verbs.index("reduce") < verbs.index("campbell") < verbs.index("run") < verbs.index("report")


def test_a_non_nlrom_command_on_the_page_is_refused():
    with pytest.raises(ValueError, match="only nlrom commands"):
        tutorial.commands("```console\n$ rm -rf meshes\n```\n")


def test_the_case_files_on_the_page_are_the_committed_ones():
    shown = tutorial.case_files()
    committed = {path.name: path.read_text() for path in (DOCS / "tutorial").glob("*.toml")}
    assert shown == committed


def test_every_picture_on_the_page_is_committed_and_small():
    references = tutorial.images()
    assert 1 <= len(references) <= 10
    for reference in references:
        picture = DOCS / reference
        assert picture.is_file(), reference
        assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", reference
        assert picture.stat().st_size < tutorial.MAX_IMAGE_BYTES, reference
    stray = {p.relative_to(DOCS).as_posix() for p in (DOCS / "img" / "tutorial").glob("*")} - set(references)
    assert not stray, f"pictures in docs/img/tutorial the page does not show: {sorted(stray)}"


def test_every_command_exits_0_and_draws_the_pages_pictures(ran):
    out, printed = ran
    assert list(printed) == list(dict.fromkeys(tutorial.commands()))
    for reference in tutorial.images():
        picture = tutorial.produced(out, reference)
        assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", reference


def _closed_form_contact_ratio(pinion, gear, pair):
    """eps_alpha = (sqrt(r_a1^2 - r_b1^2) + sqrt(r_a2^2 - r_b2^2) - a sin(alpha_wt)) / p_bt, with
    cos(alpha_wt) = (r_b1 + r_b2) / a and the transverse base pitch p_bt = 2 pi r_b1 / z1."""
    rb1, ra1, rb2, ra2 = (
        pinion["base_radius_mm"],
        pinion["tip_radius_mm"],
        gear["base_radius_mm"],
        gear["tip_radius_mm"],
    )
    a = pair["centre_distance_mm"]
    alpha_wt = math.acos((rb1 + rb2) / a)
    path = math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a * math.sin(alpha_wt)
    return path / (2 * math.pi * rb1 / pinion["teeth"])


def test_contact_ratios_are_the_closed_forms(ran):
    """The spur pair's eps_alpha and the helical pair's eps_alpha and eps_beta, from the radii and
    the centre distance nlrom prints; the V-zero pair keeps the standard centre distance."""
    out, _ = ran
    spur = _json(out, "geometry", "my_pair.toml")
    assert spur["pair"]["transverse_contact_ratio"] == pytest.approx(_closed_form_contact_ratio(**spur), rel=1e-9)
    assert spur["pair"]["centre_distance_mm"] == pytest.approx(2.5 * (19 + 31) / 2, rel=1e-12)
    assert 1.5 < spur["pair"]["transverse_contact_ratio"] < 1.6  # the page reads 1.573
    helical = _json(out, "geometry", "my_helical.toml")
    assert helical["pair"]["transverse_contact_ratio"] == pytest.approx(_closed_form_contact_ratio(**helical), rel=1e-9)
    overlap = 20.0 * math.sin(math.radians(15.0)) / (math.pi * 2.5)  # b sin(beta) / (pi m_n)
    assert helical["pair"]["overlap_ratio"] == pytest.approx(overlap, rel=1e-9)


def test_the_mesh_mode_of_the_rom_is_the_campbell_mode_and_the_run_resonates_on_its_crossings(ran):
    """reduce's mesh mode is the Campbell diagram's mode 1 (the one carrying most of the static
    DTE); each crossing is at 60 f / (h z_p); the run's largest DTE peak lies on the crossing of
    its own harmonic (3 %), and its mean DTE is the LTCA's mean STE at that torque (3 %)."""
    out, printed = ran
    rom = _json(out, "reduce", "my_pair.toml")
    assert rom["cached"], "reduce --json should reuse the ROM the tutorial built"
    for body in ("pinion", "gear"):
        assert rom["accuracy"][body]["max_freq_error_pct"] < 1e-3 and rom["accuracy"][body]["min_mac"] > 0.999
    mesh = rom["mesh_mode_Hz"]
    assert 0 < mesh["min"] <= mesh["mean"] <= mesh["max"]

    campbell = _json(out, "campbell", "my_pair.toml", "--result", "results/my_pair/run_25Nm.h5")
    mode = campbell["modes_Hz"][0]
    assert mode["mean"] == pytest.approx(mesh["mean"], rel=1e-9)
    assert mode["participation"] > 0.5
    for crossing in campbell["crossings"]:
        assert crossing["speed_rpm"] == pytest.approx(
            60 * crossing["frequency_Hz"] / (crossing["harmonic"] * 19), rel=1e-9
        )

    report = _json(out, "report", "results/my_pair/run_25Nm.h5")
    assert report["status"] == "complete" and not report["peak_at_edge"]
    peak = max(report["peaks"], key=lambda p: p["mean_dte_um"])
    assert peak["speed_rpm"] == pytest.approx(report["speed_at_peak_rpm"])
    crossing = next(c for c in campbell["crossings"] if c["mode"] == 1 and c["harmonic"] == peak["harmonic"])
    assert peak["speed_rpm"] == pytest.approx(crossing["speed_rpm"], rel=0.03)
    assert mode["min"] <= peak["frequency_Hz"] <= mode["max"]

    stiffness = printed["nlrom stiffness my_pair.toml --png figures/stiffness"]
    ste_mean_um = float(re.search(r"25\.0 N m drive: .*?STE mean ([0-9.]+) um", stiffness).group(1))
    assert report["dte_mean_um"] == pytest.approx(ste_mean_um, rel=0.03)


def test_the_lumped_run_up_peaks_at_the_mesh_resonance(ran):
    """The helical run-up's envelope peaks at the primary resonance of the mesh mode (the highest
    of the 6-DOF modes here), 60 f / z_p, within 3 %, and loses contact there; the PEM mean
    stiffness is ISO 6336's within 10 %."""
    out, _ = ran
    runup = _json(out, "lumped", "my_helical.toml", "--study", "runup")
    mesh_mode_rpm = 60 * max(runup["natural_frequencies_Hz"]) / 19
    assert runup["peak_speed_rpm"] == pytest.approx(mesh_mode_rpm, rel=0.03)
    low, high = runup["contact_loss_band_rpm"]
    assert low <= runup["peak_speed_rpm"] <= high
    stiffness = _json(out, "lumped", "my_helical.toml", "--study", "stiffness")
    assert stiffness["mean_N_per_m"] == pytest.approx(stiffness["iso6336_normal_N_per_m"], rel=0.10)


def test_the_sweep_shows_the_tip_relief_calming_the_resonance(ran):
    """Every point done; 6 um of tip relief lowers the resonant DTE at both torques, and by more
    than half at 25 N m, the load it suits."""
    out, _ = ran
    with open(out / "results" / "sweeps" / "my_sweep" / "catalogue.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    assert [row["status"] for row in rows] == ["done"] * 4
    peak = {(float(r["torque_Nm"]), float(r["contact.tip_relief_um"])): float(r["peak_mean_dte_um"]) for r in rows}
    for torque in (25.0, 50.0):
        assert peak[torque, 6.0] < peak[torque, 0.0]
    assert peak[25.0, 6.0] < 0.5 * peak[25.0, 0.0]
