"""``nlrom lumped``: JSON contract and physics of the [Backside-6DOF] run-up; bad input exits 2."""

import json

import pytest

from conftest import CASES
from nlrom.cli import main


def _run_json(capsys, *argv):
    assert main(["lumped", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_runup_json_and_superharmonic_peak(capsys, tmp_path):
    """[Backside-6DOF] run-up 0 -> 10000 rpm at 500 rad/s^2: the mesh mode (4161 Hz with the
    geometry's masses) lies above 10000 rpm, so the largest response is its second-order
    super-harmonic resonance at half its speed, 13140 / 2 = 6570 rpm."""
    out = _run_json(capsys, str(CASES / "helical_backside.toml"), "--study", "runup", "--png", str(tmp_path))
    assert {"peak_speed_rpm", "band_rpm", "peak_amplitude", "amplitude_quantity"} <= out.keys()
    primary = max(out["resonance_speeds_rpm"])
    assert out["peak_speed_rpm"] == pytest.approx(primary / 2, rel=0.03)
    lo, hi = out["band_rpm"]
    assert lo < out["peak_speed_rpm"] < hi
    assert out["peak_amplitude"] > 0
    assert (tmp_path / "helical_backside_runup.png").stat().st_size > 10000
    assert (tmp_path / "helical_backside_runup_spectrogram.png").stat().st_size > 10000
    assert not list(tmp_path.glob("*partial*"))


def test_run_down_json(capsys):
    """--run-down plays the ramp backwards (10000 -> 0 rpm); the teeth stay in contact with the
    geometry's masses, so the contact-loss band is null, and the super-harmonic peak is the
    run-up's (a linear resonance does not depend on the sweep direction at this rate)."""
    case = str(CASES / "helical_backside.toml")
    down = _run_json(capsys, case, "--study", "runup", "--run-down")
    up = _run_json(capsys, case, "--study", "runup")
    assert (up["sweep_direction"], down["sweep_direction"]) == ("up", "down")
    assert up["contact_loss_band_rpm"] is None and down["contact_loss_band_rpm"] is None
    assert down["contact_loss_events"] == 0
    assert down["peak_speed_rpm"] == pytest.approx(up["peak_speed_rpm"], abs=100)


def test_stiffness_json(capsys):
    out = _run_json(capsys, str(CASES / "helical_backside.toml"), "--study", "stiffness")
    assert out["mean_N_per_m"] == pytest.approx(out["iso6336_normal_N_per_m"], rel=1e-12)
    assert 0 < out["peak_to_peak_N_per_m"] < out["mean_N_per_m"]
    assert len(out["harmonics_N_per_m"]) == 10


def test_backlash_study_json(capsys):
    """[Backside-6DOF]'s backlash study from the CLI, one b (8 um): the masses scaled so that the mesh
    mode sits at the paper's 7500 rpm; contact is lost; the softening resonance peaks below it;
    Model A (a distinct back-side stiffness) gives the larger peak where the back flank is hit
    often, as [Backside-6DOF] argues (the whole study: tests/test_lumped_backlash.py)."""
    out = _run_json(capsys, str(CASES / "helical_backside.toml"), "--study", "backlash", "--half-backlash-um", "8")
    assert out["half_backlash_um"] == [8.0] and out["mesh_mode_rpm"] == pytest.approx(7500, rel=1e-9)
    a, b = out["models"]["A"][0], out["models"]["B"][0]
    assert a["contact_loss_events"] > 0 and b["contact_loss_events"] > 0
    assert max(a["peak_speed_rpm"], b["peak_speed_rpm"]) < 7500
    assert a["peak_amplitude"] > 1.1 * b["peak_amplitude"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["cases/helical_backside.toml", "--torque", "-5"], "--torque"),
        (["cases/helical_backside.toml", "--study", "backlash", "--png", "out"], "--png"),
    ],
)
def test_bad_input_exits_2(capsys, argv, message):
    argv[0] = str(CASES.parent / argv[0])
    assert main(["lumped", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_ltca_fit_without_enough_loads_exits_2(capsys, tmp_path):
    text = (
        (CASES / "ev_helical.toml").read_text().replace('stiffness_source = "fourier"', 'stiffness_source = "ltca_fit"')
    )
    text = text.replace("torques_Nm = [80.0, 100.0, 120.0]", "torques_Nm = [80.0, 100.0]", 1)
    (tmp_path / "ltca.toml").write_text(text)
    assert main(["lumped", str(tmp_path / "ltca.toml"), "--study", "stiffness"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "stiffness_source" in err[0]
