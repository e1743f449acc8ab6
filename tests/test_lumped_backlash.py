"""[Backside-6DOF] backlash study (b = 4, 8, 10, 12 um) and Model A (distinct k2) vs Model B (k2 = k1)."""

import math

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.geometry import pair_geometry
from nlrom.lumped.model import helical_pair_model, simulate
from nlrom.lumped.runup import default_time_step, speed_law_from_case
from nlrom.stiffness.series import reversed_and_shifted
from nlrom.lumped.stiffness import coast_geometry_back_side, mesh_stiffness_from_case
from nlrom.lumped.studies import backlash_study


def test_back_side_is_drive_shape_reversed_and_shifted():
    """k2(phi) = k1(delta - phi), checked pointwise; same mean and harmonic magnitudes."""
    case = load_case(CASES / "helical_backside.toml")
    pair = pair_geometry(case)
    drive, _ = mesh_stiffness_from_case(case, pair)
    back = coast_geometry_back_side(drive, pair)
    phi = np.linspace(0, 7, 50)
    delta = 1.2345
    np.testing.assert_allclose(
        reversed_and_shifted(drive, delta, "").evaluate(phi), drive.evaluate(delta - phi), rtol=1e-12
    )
    np.testing.assert_allclose(back.harmonic_amplitudes, drive.harmonic_amplitudes, rtol=1e-12)
    assert back.mean == drive.mean and back != drive


@pytest.fixture(scope="module")
def study():
    return backlash_study(load_case(CASES / "helical_backside.toml"))


def test_seed_000_backlash_study(study):
    """Masses scaled (one factor, 3.07) so that the mesh mode sits at the paper's 7500 rpm;
    808.5 N m, ISO 6336 + GVSB k1, zeta_m 0.03, 0 -> 10000 rpm at 500 rad/s^2.

    Measured (peak rpm, -3 dB band, peak half p-p dynamic DTE um), Model B / Model A:
    b = 4: 7125 [6750, 7300] 52.1 / 7225 [6850, 7400] 59.7;  b = 8: 6825 [6750, 6950] 54.5 /
    6925 [6750, 7100] 63.6;  b = 10: 6775 [6750, 7000] 44.5 / 6775 [6750, 6950] 45.6;
    b = 12: 6775 [6750, 7100] 43.4 / 6775 [6750, 7100] 43.3.
    What holds (asserted): contact is lost at every b; the resonance is a softening one, its
    peak below the linear 7500 rpm and moving down with backlash (4 -> 12 um); back-side
    impacts fall as b grows; Model A gives the larger peak where the back flank is hit often
    (b = 4 and 8 um: +15 % and +17 %), as [Backside-6DOF] argues, and the two models agree once
    back contact is rare (b >= 10 um). The -3 dB band does not widen monotonically with b
    (550, 200, 250, 350 rpm for Model B); the contact-loss band is the test below."""
    out = study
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


def _linear_separation(study, direction):
    """Independent reference: the linear pair (b = 0, k2 = k1, the study's scaled masses),
    integrated directly; speed range (rpm) where lambda < 0, i.e. where the teeth of any
    backlash model would first separate (lambda - b is the same trajectory for every b until
    the first separation)."""
    case = load_case(CASES / "helical_backside.toml")
    pair = pair_geometry(case)
    drive, _ = mesh_stiffness_from_case(case, pair)
    s = study["mass_scale"]
    base = helical_pair_model(case, drive=drive, back=drive, pair=pair)
    m = base.with_changes(
        half_backlash=0.0,
        pinion_mass=base.pinion_mass * s,
        gear_mass=base.gear_mass * s,
        pinion_inertia=base.pinion_inertia * s,
        gear_inertia=base.gear_inertia * s,
    )
    law = speed_law_from_case(case)
    start, acc = (law.speed_start, law.acceleration) if direction == "up" else (law.speed_end, -law.acceleration)
    r = simulate(m, law.duration, default_time_step(m, law.speed_end), start, acc, record_every=2)
    speed = r.pinion_speed[r.dte < 0] * 30 / math.pi
    return float(speed.min()), float(speed.max()), law


def test_contact_loss_band_widens_with_backlash_on_the_run_down_only(study):
    """[Backside-6DOF]'s resonance region read as the speed range of the nonlinear (contact-loss)
    regime. Physics: lambda -> lambda - b maps the drive-side equations onto themselves, so
    every backlash follows the same trajectory until the teeth first separate; separation
    starts where the linear response reaches the static deflection (the same speeds for all b)
    and the softening branch it jumps onto survives *below* that speed for longer the larger
    the free flight 2 b. A run-up enters that branch at the b-independent linear onset; only a
    run-down follows it down to its b-dependent end (the classical sweep-direction hysteresis).

    Measured (rpm): linear pair lambda < 0 over 6717.9-8143.2 (up), 6713.3-8138.0 (down).
    Run-up contact-loss band, b = 4/8/10/12 um, Models A and B: 6717.9-8141.3 every time.
    Run-down: 6412.4, 6031.8, 5864.5 (B 5862.4), 5710.9 to 8138.0, widths 1726, 2106, 2274,
    2427 rpm, i.e. 0.855, 0.804, 0.782, 0.761 to 1.085 omega_0 (seed: 0.91-1.10, 0.79-1.28,
    0.75-1.38 for 8/10/12 um: the lower edges move as the paper's, the upper edge stays at the
    linear threshold); the run-down peak falls 7125 (A) / 7025 (B), 6625/6575, 6425/6375,
    6175/6175. Model A and B share the band edges (the back flank neither starts nor ends the
    regime), against the paper's broader Model A."""
    up_lo, up_hi, law = _linear_separation(study, "up")
    down_lo, down_hi, _ = _linear_separation(study, "down")
    # tolerance: three mesh periods of sweep at the band's top speed
    rate = law.acceleration * 30 / math.pi  # rpm/s
    tol = 3 * rate * 60.0 / (load_case(CASES / "helical_backside.toml").pinion.teeth * up_hi)
    for label in ("A", "B"):
        ups = [r["contact_loss_band_rpm"] for r in study["models"][label]]
        downs = [r["contact_loss_band_rpm"] for r in study["run_down"][label]]
        for lo, hi in ups:  # run-up: entry at the linear onset, exit at the linear threshold, whatever b
            assert lo == pytest.approx(up_lo, abs=tol)
            assert hi == pytest.approx(up_hi, abs=tol)
        for lo, hi in downs:  # run-down: entry at the linear threshold, exit far below the linear onset
            assert hi == pytest.approx(down_hi, abs=tol)
            assert lo < down_lo - 10 * tol
        lows = [lo for lo, _ in downs]
        widths = [hi - lo for lo, hi in downs]
        assert all(np.diff(lows) < -10 * tol) and all(np.diff(widths) > 10 * tol)
        peaks = [r["peak_speed_rpm"] for r in study["run_down"][label]]
        assert all(np.diff(peaks) < 0)
    for ra, rb in zip(study["run_down"]["A"], study["run_down"]["B"]):
        assert ra["contact_loss_band_rpm"] == pytest.approx(rb["contact_loss_band_rpm"], abs=tol)
    for direction in ("up", "down"):
        assert study["linear_separation_rpm"][direction] == pytest.approx(
            list(_linear_separation(study, direction)[:2]), abs=1e-6
        )
