"""Seed 000 backlash study (b = 4, 8, 10, 12 um) and Model A (distinct k2) vs Model B (k2 = k1)."""

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.geometry import pair_geometry
from nlrom.lumped.stiffness import coast_geometry_back_side, mesh_stiffness_from_case, reversed_and_shifted
from nlrom.lumped.studies import backlash_study


def test_back_side_is_drive_shape_reversed_and_shifted():
    """k2(phi) = k1(delta - phi), checked pointwise; same mean and harmonic magnitudes."""
    case = load_case(CASES / "helical_backside.toml")
    pair = pair_geometry(case)
    drive, _ = mesh_stiffness_from_case(case, pair)
    back = coast_geometry_back_side(drive, pair)
    phi = np.linspace(0, 7, 50)
    delta = 1.2345
    np.testing.assert_allclose(reversed_and_shifted(drive, delta, "").evaluate(phi), drive.evaluate(delta - phi),
                               rtol=1e-12)
    np.testing.assert_allclose(back.harmonic_amplitudes, drive.harmonic_amplitudes, rtol=1e-12)
    assert back.mean == drive.mean and back != drive


def test_seed_000_backlash_study():
    """Masses scaled (one factor, 3.07) so that the mesh mode sits at the seed's 7500 rpm;
    808.5 N m, ISO 6336 + GVSB k1, zeta_m 0.03, 0 -> 10000 rpm at 500 rad/s^2.

    Measured (peak rpm, -3 dB band, peak half p-p dynamic DTE um), Model B / Model A:
    b = 4: 7125 [6750, 7300] 52.1 / 7225 [6850, 7400] 59.7;  b = 8: 6825 [6750, 6950] 54.5 /
    6925 [6750, 7100] 63.6;  b = 10: 6775 [6750, 7000] 44.5 / 6775 [6750, 6950] 45.6;
    b = 12: 6775 [6750, 7100] 43.4 / 6775 [6750, 7100] 43.3.
    What holds (asserted): contact is lost at every b; the resonance is a softening one, its
    peak below the linear 7500 rpm and moving down with backlash (4 -> 12 um); back-side
    impacts fall as b grows; Model A gives the larger peak where the back flank is hit often
    (b = 4 and 8 um: +15 % and +17 %), as seed 000 argues, and the two models agree once
    back contact is rare (b >= 10 um). What does not hold: the -3 dB band does not widen
    monotonically with b (550, 200, 250, 350 rpm for Model B); the seed's widening is not
    reproduced by this model, see docs/validation.md."""
    out = backlash_study(load_case(CASES / "helical_backside.toml"))
    assert out["mesh_mode_rpm"] == pytest.approx(7500, rel=1e-9)
    a, b = out["models"]["A"], out["models"]["B"]
    for rows in (a, b):
        assert all(r["contact_loss_events"] > 0 for r in rows)
        peaks = [r["peak_speed_rpm"] for r in rows]
        assert max(peaks) < 7500 and peaks[-1] < peaks[0]
        backs = [r["back_contact_records"] for r in rows]
        assert backs[0] > backs[1] > backs[2] > backs[3]
    for i in (0, 1):  # frequent back contact: Model A larger
        assert a[i]["peak_amplitude"] > 1.1 * b[i]["peak_amplitude"]
    for i in (2, 3):  # rare back contact: the models agree
        assert a[i]["peak_amplitude"] == pytest.approx(b[i]["peak_amplitude"], rel=0.05)
