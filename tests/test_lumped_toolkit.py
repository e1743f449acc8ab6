"""Toolkit studies: RMS map, bifurcation / Poincare, Lyapunov sweep, amplitude cloud; parallel
sweeps identical to serial ones; their CLI.

Independent values: the resonance speeds come from the eigenvalues of the linearised 6-DOF
(scipy ``eigh``); the parametric-instability threshold of the cloud from first-order harmonic
balance of the damped Mathieu equation, kappa_c = 4 zeta at Omega = 2.
"""

import json

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.cli import main
from nlrom.lumped.model import helical_pair_model
from nlrom.lumped.nonlinear import ClearanceSystem, amplitude_cloud, bifurcation, lyapunov_sweep
from nlrom.lumped.rms_map import mesh_mode_shares, rms_map


def test_rms_map_peak_at_primary_resonance_of_the_mesh_coupled_mode():
    """ev_helical ([Du2020] pair, k = 1e9 + 0.2e9 cos phi): the mode with the largest
    mesh-energy share among those whose primary resonance lies in 1500..20000 rpm is mode 3,
    4409 Hz (share 0.13), i.e. 60 f / z_p = 12026 rpm. On a 0.5 % grid around it the RMS
    peak sits there. Measured: -0.75 % (-0.5 % with a 2 % fluctuation: the off-resonant
    mesh mode at 11720 Hz adds a background that pulls the apparent peak; antiresonance near
    12900 rpm)."""
    case = load_case(CASES / "ev_helical.toml")
    model = helical_pair_model(case, torque=100.0)
    frequencies, shares = mesh_mode_shares(model)
    in_range = [i for i, f in enumerate(frequencies) if 1500 <= 60 * f / model.pinion_teeth <= 20000]
    mode = max(in_range, key=lambda i: shares[i])
    resonance = 60 * frequencies[mode] / model.pinion_teeth
    speeds = np.linspace(0.97, 1.03, 13) * resonance
    result = rms_map(case, speeds, (100.0,), workers=2)
    peak = speeds[int(np.argmax(result.rms[100.0]))]
    assert peak == pytest.approx(resonance, rel=0.01)
    assert result.events[100.0].sum() == 0  # linear regime: no contact loss


def test_rms_map_superharmonic_peak_and_parallel_equals_serial():
    """helical_backside ([Backside-6DOF]): the mesh mode (4161 Hz, share 0.99) resonates at
    13140 rpm, above the grid; the second super-harmonic at 6570 rpm dominates 6180..6960 rpm
    (1 % grid). Measured: peak on the grid point at 6570 rpm (0.0 %). The same map computed
    by 2 processes and serially is bit-identical."""
    case = load_case(CASES / "helical_backside.toml")
    model = helical_pair_model(case)
    frequencies, shares = mesh_mode_shares(model)
    half = 60 * frequencies[int(np.argmax(shares))] / model.pinion_teeth / 2
    speeds = np.linspace(0.94, 1.06, 13) * half
    parallel = rms_map(case, speeds, workers=2)
    serial = rms_map(case, speeds, workers=1)
    torque = parallel.torques[0]
    assert np.array_equal(parallel.rms[torque], serial.rms[torque])
    peak = speeds[int(np.argmax(parallel.rms[torque]))]
    assert peak == pytest.approx(half, rel=0.006)


def test_bifurcation_periodic_and_chaotic_and_lyapunov_sign_agree():
    """Kahraman-Singh oscillator (zeta 0.05, F_m 0.1): F_a 0.1 at Omega 0.5 is period-1 (one
    Poincare point) with exponent -zeta; F_a 0.4 at Omega 0.9 is chaotic (every sample
    distinct) with a positive exponent. Measured: 1 point, -0.0500; 60 points, +0.088."""
    periodic = ClearanceSystem(force_amplitude=0.1)
    chaotic = ClearanceSystem(force_amplitude=0.4)
    a = bifurcation(periodic, [0.5], sample_periods=60, workers=1)
    b = bifurcation(chaotic, [0.9], sample_periods=60, workers=1)
    assert a["distinct_points"] == [1] and len(a["samples"][0]) == 60
    assert b["distinct_points"][0] >= 55
    la = lyapunov_sweep(periodic, [0.5], intervals=300, workers=1)["largest_exponent"][0]
    lb = lyapunov_sweep(chaotic, [0.9], intervals=300, workers=1)["largest_exponent"][0]
    assert la == pytest.approx(-0.05, rel=0.02)
    assert lb > 0.03


def test_friction_5dof_sweep_lyapunov_sign_follows_the_bifurcation_diagram():
    """[Friction-5DOF] torsional equation (k_k 0.2, f_m 0.05, f_aT 0.1, zeta 0.05) over Omega_h 1..2.25:
    wherever the section is period-1 or period-2 the exponent is negative, wherever every
    sample is distinct it is positive; both kinds occur (chaos near 1.4, as the paper reports
    near 1.415). The parallel sweep equals the serial one."""
    system = ClearanceSystem(
        zeta=0.05, mean_force=0.05, force_amplitude=0.0, stiffness_modulation=0.2, error_amplitude=0.1
    )
    omegas = [1.05, 1.3, 1.4, 1.5, 1.8, 2.0]
    out = lyapunov_sweep(system, omegas, intervals=300, sample_periods=40, workers=2)
    serial = lyapunov_sweep(system, omegas, intervals=300, sample_periods=40, workers=1)
    assert out == serial
    kinds = set()
    for points, exponent in zip(out["distinct_points"], out["largest_exponent"]):
        if points <= 2:
            assert exponent < -0.01
            kinds.add("periodic")
        elif points >= 38:
            assert exponent > 0.01
            kinds.add("chaotic")
    assert kinds == {"periodic", "chaotic"}


def test_cloud_parametric_instability_threshold():
    """Omega = 2, no external force: k_k below 4 zeta = 0.2 leaves only the small forced
    response k_k F_m / |1 - Omega^2| (0.1 * 0.1 / 3 = 0.0033); above it the principal
    parametric resonance grows until contact loss limits it (amplitude above the mean
    deflection F_m: the teeth separate). Measured: 0.00333 and 0.141."""
    system = ClearanceSystem(zeta=0.05, mean_force=0.1, force_amplitude=0.0)
    out = amplitude_cloud(system, [2.0], [0.1, 0.3], transient_periods=300, sample_periods=20, workers=2)
    below, above = out["amplitude"][0][0], out["amplitude"][1][0]
    assert below == pytest.approx(0.1 * 0.1 / 3, rel=0.05)
    assert above > 0.1 and above > 20 * below


@pytest.mark.parametrize(
    "study, keys",
    [
        ("bifurcation", {"omega", "samples", "distinct_points"}),
        ("lyapunov", {"omega", "largest_exponent"}),
        ("cloud", {"omega", "stiffness_fluctuation", "amplitude"}),
    ],
)
def test_nonlinear_cli_json_and_png(capsys, tmp_path, study, keys):
    argv = [
        "lumped",
        str(CASES / "friction_helical.toml"),
        "--study",
        study,
        "--omega",
        "1.3:1.5:3",
        "--json",
        "--png",
        str(tmp_path),
        "--fluctuation",
        "0.1:0.2:2",
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert keys <= out.keys()
    assert out["omega"] == [1.3, 1.4, 1.5]
    assert (tmp_path / f"friction_helical_{study}.png").stat().st_size > 5000


def test_rms_map_cli_json(capsys, tmp_path):
    argv = [
        "lumped",
        str(CASES / "ev_helical.toml"),
        "--study",
        "rms-map",
        "--speeds-rpm",
        "4000:12000:3",
        "--torques-nm",
        "80,120",
        "--json",
        "--png",
        str(tmp_path),
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["speeds_rpm"] == [4000.0, 8000.0, 12000.0]
    assert set(out["rms"]) == {"80", "120"}
    # linear regime: RMS proportional to the torque (static deflection and its modulation scale with it)
    assert np.allclose(np.array(out["rms"]["120"]) / np.array(out["rms"]["80"]), 1.5, rtol=1e-6)
    assert (tmp_path / "ev_helical_rms-map.png").stat().st_size > 5000


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--study", "rms-map", "--speeds-rpm", "10:5:3"], "--speeds-rpm"),
        (["--study", "rms-map", "--torques-nm", "80,x"], "--torques-nm"),
        (["--study", "bifurcation", "--omega", "1:2"], "--omega"),
        (["--study", "cloud", "--fluctuation", "0:1.5:3"], "--fluctuation"),
        (["--study", "lyapunov", "--workers", "0"], "--workers"),
    ],
)
def test_sweep_bad_input_exits_2(capsys, tmp_path, argv, message):
    case = "ev_helical.toml" if "rms-map" in argv else "friction_helical.toml"
    assert main(["lumped", str(CASES / case), *argv, "--png", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not list(tmp_path.iterdir())
