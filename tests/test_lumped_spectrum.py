"""Steady spectrum and mesh-force hysteresis ([Backside-6DOF]'s PSD and one-cycle loops).

Independent values: Parseval (PSD integral = mean square of the acceleration); a period-1
response has lines only at the mesh harmonics; for constant stiffness the loop area
closed-integral F dlambda equals the mesh-damping dissipation integral c_m lambda'^2 dt over
the contact time. Measured (ev_helical, impact only, 12000 rpm, with contact loss): loop vs
dissipation 6.5e-3 and 1.6e-3 apart at 40 and 80 steps per period (second order, the impact
pulse's jumps in lambda''), 4.1e-4 at 160.
"""

import json
import math

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.cli import main
from nlrom.lumped.impact import with_excitation
from nlrom.lumped.model import helical_pair_model
from nlrom.lumped.spectrum import steady_spectrum


def _dissipation(model, summary, result):
    cb, sb = math.cos(model.base_helix_angle), math.sin(model.base_helix_angle)
    s = result.state
    rate = cb * (s[:, 5] - s[:, 7] + s[:, 9]) + sb * (s[:, 6] - s[:, 8])
    n = len(summary["hysteresis"]["dte_um"])
    seg = slice(len(rate) - n, len(rate))
    power = np.where(result.mode[seg] != 0, model.mesh_damping * rate[seg] ** 2, 0.0)
    return float(np.sum(0.5 * (power[1:] + power[:-1])) * result.time_step)


def test_hysteresis_loop_area_is_the_mesh_damping_dissipation():
    case = load_case(CASES / "ev_helical.toml")
    model = with_excitation(helical_pair_model(case, torque=100.0), case, "impact")
    speed = 12000 * math.pi / 30
    mismatch = []
    for steps in (40, 80):
        summary, result = steady_spectrum(model, speed, measure_periods=8, steps_per_period=steps)
        assert summary["gap_edge_crossings"] > 0  # contact is lost: the gap part of the loop is F = 0
        area = summary["hysteresis"]["loop_area_J"]
        mismatch.append(abs(area / _dissipation(model, summary, result) - 1))
    assert mismatch[1] < 2.5e-3
    assert mismatch[0] / mismatch[1] > 3.5  # second order: the mismatch is quadrature, not physics


def test_period_one_spectrum_has_only_mesh_harmonics_and_obeys_parseval():
    """[Backside-6DOF] pair at 10000 rpm (post-resonance of the super-harmonic, teeth in contact)."""
    model = helical_pair_model(load_case(CASES / "helical_backside.toml"))
    summary, result = steady_spectrum(model, 10000 * math.pi / 30)
    assert summary["gap_edge_crossings"] == 0
    harmonics = np.array(summary["mesh_harmonics_m_s2"])
    assert max(p["amplitude_m_s2"] for p in summary["other_peaks"]) < 1e-6 * harmonics.max()
    _, acceleration = result.force_and_acceleration()
    a = acceleration[:-1]
    psd = np.array(summary["psd_m2_s4_per_Hz"])
    spectrum = np.fft.rfft(a) / len(a)
    full = 2 * np.abs(spectrum) ** 2
    assert np.sum(psd) * summary["frequency_resolution_Hz"] == pytest.approx(np.sum(full[: len(psd)]), rel=1e-12)
    assert np.sum(full) - full[0] / 2 - (full[-1] / 2 if len(a) % 2 == 0 else 0) == pytest.approx(
        np.mean(a**2), rel=1e-9
    )
    # the lines listed sum to (almost) all of the signal's power
    assert 0.5 * np.sum(harmonics**2) == pytest.approx(np.mean(a**2), rel=1e-6)


def test_spectrum_cli_json_and_png(capsys, tmp_path):
    argv = [
        "lumped",
        str(CASES / "ev_helical.toml"),
        "--study",
        "spectrum",
        "--speed-rpm",
        "12000",
        "--excitation",
        "impact",
        "--json",
        "--png",
        str(tmp_path),
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mesh_frequency_Hz"] == pytest.approx(22 * 200.0)
    assert len(out["mesh_harmonics_m_s2"]) == 20 and out["hysteresis"]["loop_area_J"] > 0
    assert (tmp_path / "ev_helical_spectrum.png").stat().st_size > 10000
