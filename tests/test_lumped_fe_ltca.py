"""The FE LTCA as the stiffness source of the lumped models (issue 7, item 2)."""

import math

import numpy as np
import pytest

from nlrom.case import parse_case
from nlrom.contact.ltca import harmonics
from nlrom.contact.study import mesh_stiffness_study
from nlrom.lumped.stiffness import FE_LTCA_POSITIONS, fe_ltca_stiffness, mesh_stiffness_from_case

from conftest import CASES


def test_fe_ltca_source_carries_the_ltca_drive_and_coast_curves():
    text = (
        (CASES / "brake_helical.toml").read_text().replace('stiffness_source = "pem"', 'stiffness_source = "fe_ltca"')
    )
    case = parse_case(text, "brake_fe_ltca.toml")
    drive, coast = mesh_stiffness_from_case(case)
    study = mesh_stiffness_study(case, [case.manoeuvre.torques[0]], FE_LTCA_POSITIONS)
    beta_b = math.atan(
        math.tan(math.radians(17.0)) * math.cos(math.atan(math.tan(math.radians(20.0)) / math.cos(math.radians(17.0))))
    )
    to_normal = 1 / math.cos(beta_b) ** 2
    for source, flank in ((drive, study.drive), (coast, study.coast)):
        k = flank.secant_stiffness[0] * to_normal
        assert source.mean == pytest.approx(k.mean(), rel=1e-12)
        amplitude, _ = harmonics(k, source.harmonics)
        assert source.harmonic_amplitudes == pytest.approx(amplitude, rel=1e-9)
        tau = np.arange(FE_LTCA_POSITIONS) / FE_LTCA_POSITIONS
        residual = source.evaluate(2 * np.pi * tau) - k
        assert np.abs(residual).max() < 0.5 * np.ptp(k)  # truncated series stays near the samples
    assert drive.mean == pytest.approx(coast.mean, rel=0.01)  # symmetric teeth
    assert not np.allclose(drive.sin_coefficients, coast.sin_coefficients, rtol=0.05)  # other phase


def test_fe_ltca_needs_a_torque(tmp_path):
    text = (CASES / "brake_helical.toml").read_text().replace("torques_Nm = [70.0, 90.0, 110.0]", "torques_Nm = []")
    case = parse_case(text, "no_torque.toml")
    from nlrom.errors import NlromInputError

    with pytest.raises(NlromInputError, match="torques_Nm"):
        fe_ltca_stiffness(case)


def test_seed_001_load_fit_reproduces_the_ltca_between_its_loads():
    """Z_j(P) = c1 + c2 P + c3 P^(2/3) fitted to the FE LTCA at 80/100/120 N m (ev_helical's
    [contact] torques) passes through them and predicts a 90 N m LTCA at every position."""
    from nlrom.case import load_case
    from nlrom.geometry import pair_geometry
    from nlrom.lumped.stiffness import ltca_load_fit

    case = load_case(CASES / "ev_helical.toml")
    fit = ltca_load_fit(case, 16)
    r_b = pair_geometry(case).pinion.base_radius
    study = mesh_stiffness_study(case, [80.0, 90.0, 120.0], 16)
    for torque, index in ((80.0, 0), (120.0, 2)):
        assert fit.ste(torque / r_b)[0] == pytest.approx(study.drive.ste[index], rel=1e-9)
    assert fit.ste(90.0 / r_b)[0] == pytest.approx(study.drive.ste[1], rel=2e-3)
    assert np.ptp(fit.coefficients[0, :, 1]) > 0  # the compliance term varies over the mesh cycle


def test_ltca_fit_source_needs_three_loads():
    from nlrom.errors import NlromInputError
    from nlrom.lumped.stiffness import ltca_load_fit

    text = (CASES / "demo.toml").read_text()
    with pytest.raises(NlromInputError, match="at least three"):
        ltca_load_fit(parse_case(text, "demo.toml"))
