"""``nlrom encoder``: the measured-DTE chain on encoder records synthesised from a known DTE.

theta_p(t) from the speed law, theta_g = (R_p theta_p - lambda(t)) / R_g with lambda = offset +
quasi-static shaft-order error + dynamic mesh-order terms. Measured: mesh line 950.0000000 Hz
(order 19.000000), amplitude 0.99999999 um (exact 1); dynamic RMS 1.7e-4 high after the
100 Hz high-pass (the 50 Hz shaft-order error leaks through the filter's skirt); acceleration
RMS 5e-9 from the discrete operator's (2 - 2 cos(w dt)) / dt^2, which is 0.74 % below omega^2
at 21 samples per mesh period; run-up envelope within 1.7e-3 of the synthesised amplitude
(end bins excluded: filter and speed-smoothing edges).
"""

import json
import math

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.cli import main
from nlrom.geometry import pair_geometry
from nlrom.post.encoder import EncoderRecord, analyse_encoders, second_derivative


@pytest.fixture(scope="module")
def radii():
    pair = pair_geometry(load_case(CASES / "helical_backside.toml"))
    return pair.pinion.base_radius, pair.gear.base_radius


def _record(radii, time, pinion_angle, dte):
    r_p, r_g = radii
    return EncoderRecord(time, pinion_angle, (r_p * pinion_angle - dte) / r_g)


def test_constant_speed_recovers_mesh_amplitude_frequency_and_acceleration(radii):
    rate, speed = 20000.0, 3000 * math.pi / 30
    t = np.arange(int(rate * 1.0)) / rate
    theta = speed * t
    f_shaft = speed / (2 * math.pi)
    f_mesh = 19 * f_shaft  # 950 Hz
    dte = (
        3e-6
        + 5e-6 * np.sin(2 * math.pi * f_shaft * t)
        + 1e-6 * np.sin(2 * math.pi * f_mesh * t + 0.3)
        + 0.3e-6 * np.sin(2 * math.pi * 2 * f_mesh * t)
    )
    analysis = analyse_encoders(_record(radii, t, theta, dte), *radii, pinion_teeth=19, highpass_hz=100.0)
    out = analysis.summary()
    assert out["dominant_frequency_Hz"] == pytest.approx(f_mesh, abs=0.05)
    assert out["dominant_order"] == pytest.approx(19.0, abs=1e-3)
    assert out["dominant_amplitude_um"] == pytest.approx(1.0, rel=2e-3)
    assert out["dte_mean_um"] == pytest.approx(3.0, abs=1e-3)
    inner = slice(2000, -2000)  # away from the filter's end effects
    rms_dyn = math.sqrt((1.0**2 + 0.3**2) / 2) * 1e-6
    assert np.sqrt(np.mean(analysis.dynamic_dte[inner] ** 2)) == pytest.approx(rms_dyn, rel=2e-3)
    w1, w2 = 2 * math.pi * f_mesh, 4 * math.pi * f_mesh
    # central differences see omega^2 sinc-like: (2 - 2 cos(w dt)) / dt^2
    dt = 1 / rate
    g1, g2 = (2 - 2 * math.cos(w1 * dt)) / dt**2, (2 - 2 * math.cos(w2 * dt)) / dt**2
    rms_acc = math.sqrt(((g1 * 1e-6) ** 2 + (g2 * 0.3e-6) ** 2) / 2)
    assert np.sqrt(np.mean(analysis.acceleration[inner] ** 2)) == pytest.approx(rms_acc, rel=2e-3)
    # the discrete operator is within 1 % of the exact omega^2 at 21 samples per mesh period
    assert g1 == pytest.approx(w1**2, rel=0.01)


def test_runup_envelope_follows_the_synthesised_amplitude(radii):
    rate = 40000.0
    t = np.arange(int(rate * 2.0)) / rate
    w0, alpha = 1000 * math.pi / 30, 1000 * math.pi / 30  # 1000 -> 3000 rpm in 2 s
    theta = w0 * t + 0.5 * alpha * t**2
    speed = w0 + alpha * t
    amplitude = 1e-6 * (0.5 + (speed * 30 / math.pi) / 3000)
    dte = 2e-6 * np.sin(theta) + amplitude * np.sin(19 * theta)
    analysis = analyse_encoders(
        _record(radii, t, theta, dte), *radii, pinion_teeth=19, highpass_hz=150.0, speed_bins=20
    )
    # half peak-to-peak of a slowly growing sine over a bin = its largest amplitude in the bin
    edges = np.linspace(speed.min(), speed.max(), 21)
    index = np.clip(np.searchsorted(edges, speed, side="right") - 1, 0, 19)
    expected = np.array([amplitude[index == b].max() for b in range(20)])
    inner = slice(1, -1)
    assert np.allclose(analysis.dte_amplitude[inner], expected[inner], rtol=0.005, atol=0)
    assert analysis.speed_bins_rpm[0] == pytest.approx(1050, abs=5)


def test_second_derivative_exact_on_cubics():
    t = np.linspace(0, 1, 101)
    x = 2 * t**3 - t**2 + 4
    assert np.allclose(second_derivative(x, t[1] - t[0]), 12 * t - 2, atol=1e-9)


def _write_csv(path, radii, header="time_s,pinion_angle_rad,gear_angle_rad"):
    rate, speed = 10000.0, 2000 * math.pi / 30
    t = np.arange(4000) / rate
    theta = speed * t
    dte = 1e-6 * np.sin(19 * theta)
    r_p, r_g = radii
    gear = (r_p * theta - dte) / r_g
    np.savetxt(
        path,
        np.column_stack([t, np.mod(theta, 2 * math.pi), np.mod(gear, 2 * math.pi)]),
        delimiter=",",
        header=header,
        comments="",
        fmt="%.17g",
    )


def test_encoder_cli_json_figures_and_overlay(capsys, tmp_path, radii):
    _write_csv(tmp_path / "rig.csv", radii)
    overlay = {
        "speeds_rpm": [1900.0, 2000.0, 2100.0],
        "dte_amplitude_um": [0.8, 1.0, 0.9],
        "acceleration_rms_m_s2": [1.0, 2.0, 1.5],
    }
    (tmp_path / "sim.json").write_text(json.dumps(overlay))
    figures = tmp_path / "fig"
    argv = [
        "encoder",
        str(tmp_path / "rig.csv"),
        "--case",
        str(CASES / "helical_backside.toml"),
        "--json",
        "--png",
        str(figures),
        "--overlay",
        str(tmp_path / "sim.json"),
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dominant_order"] == pytest.approx(19.0, abs=0.01)  # the wrapped angles were unwrapped
    assert out["dominant_amplitude_um"] == pytest.approx(1.0, rel=0.01)
    for name in ("rig_envelope.png", "rig_spectrogram.png"):
        assert (figures / name).stat().st_size > 10000
    assert not [p for p in figures.iterdir() if p.name.startswith(".partial_")]


@pytest.mark.parametrize(
    "header, extra, message",
    [
        ("time_s,pinion_angle_rad,wheel_angle_rad", [], "gear"),
        ("time_ms,pinion_angle_rad,gear_angle_rad", [], "seconds"),
        ("time_s,pinion_angle_rad,gear_angle_rad", ["--highpass-hz", "1e9"], "cutoff"),
        ("time_s,pinion_angle_rad,gear_angle_rad", ["--pinion-base-radius-mm", "20"], "base radii"),
    ],
)
def test_encoder_bad_input_exits_2(capsys, tmp_path, radii, header, extra, message):
    _write_csv(tmp_path / "rig.csv", radii, header)
    case = [] if "--pinion-base-radius-mm" in extra else ["--case", str(CASES / "helical_backside.toml")]
    figures = tmp_path / "fig"
    assert main(["encoder", str(tmp_path / "rig.csv"), *case, *extra, "--png", str(figures)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not figures.exists() or not list(figures.iterdir())
