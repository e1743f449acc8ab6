"""Clearance oscillator (Kahraman & Singh 1990 form): softening jump of the frequency sweeps
against an independent harmonic-balance continuation; compiled kernel vs its python twin."""

import numpy as np
import pytest

from nlrom.lumped.clearance import clearance_parameters, frequency_sweep, simulate_clearance
from nlrom.lumped.harmonic_balance import ClearanceHarmonicBalance, fold_frequencies, solutions_at

ZETA, MEAN_FORCE, FORCE_AMPLITUDE = 0.05, 0.1, 0.02
FREQUENCIES = np.round(np.arange(0.60, 1.2001, 0.01), 4)


@pytest.fixture(scope="module")
def balance():
    hb = ClearanceHarmonicBalance(ZETA, MEAN_FORCE, FORCE_AMPLITUDE, harmonics=16)
    omega, amplitude, coefficients = hb.branch(0.55, 1.25, step=0.01)
    return hb, omega, amplitude, coefficients


@pytest.fixture(scope="module")
def sweeps():
    return (
        frequency_sweep(FREQUENCIES, ZETA, MEAN_FORCE, FORCE_AMPLITUDE),
        frequency_sweep(FREQUENCIES[::-1], ZETA, MEAN_FORCE, FORCE_AMPLITUDE),
    )


def _padded(coefficients, harmonics_from, harmonics_to):
    out = np.zeros(2 * harmonics_to + 1)
    out[: harmonics_from + 1] = coefficients[: harmonics_from + 1]
    out[harmonics_to + 1 : harmonics_to + 1 + harmonics_from] = coefficients[harmonics_from + 1 :]
    return out


def test_harmonic_balance_is_converged_in_harmonics(balance):
    """16 vs 32 harmonics at Omega = 0.85 (three solutions), each 32-harmonic solve seeded by
    the 16-harmonic one: amplitudes agree to 1e-4 relative (measured 1.3e-5 at most)."""
    hb, omega, _, coefficients = balance
    assert len(fold_frequencies(omega)) == 2
    fine = ClearanceHarmonicBalance(ZETA, MEAN_FORCE, FORCE_AMPLITUDE, harmonics=32, samples=1024)
    for i in range(len(omega) - 1):
        if (omega[i] - 0.85) * (omega[i + 1] - 0.85) <= 0:
            coarse = hb.solve(coefficients[i], 0.85)
            refined = fine.solve(_padded(coarse, 16, 32), 0.85)
            assert fine.amplitude(refined) == pytest.approx(hb.amplitude(coarse), rel=1e-4)


@pytest.mark.slow
def test_harmonic_balance_folds_converged():
    """Folds with 16 harmonics 0.909044 / 0.797999, with 32: 0.909043 / 0.798005."""
    coarse = ClearanceHarmonicBalance(ZETA, MEAN_FORCE, FORCE_AMPLITUDE, harmonics=16)
    fine = ClearanceHarmonicBalance(ZETA, MEAN_FORCE, FORCE_AMPLITUDE, harmonics=32, samples=1024)
    folds = [sorted(fold_frequencies(b.branch(0.55, 1.25, step=0.01)[0])) for b in (coarse, fine)]
    np.testing.assert_allclose(folds[0], folds[1], rtol=1e-4)


def test_frequency_sweeps_show_softening_jump_and_match_harmonic_balance(balance, sweeps):
    """zeta = 0.05, F_m = 0.1, F_a = 0.02 (F_a / F_m = 0.2). Harmonic balance: three periodic
    solutions for 0.798 < Omega < 0.909, folds at both ends, the resonance bent below the
    linear natural frequency 1 (softening: contact loss removes stiffness). Time integration
    (RK4 with located gap edges, 256 steps per period, 80 periods to settle, state carried
    from one Omega to the next): the sweep up stays on the lower branch up to 0.90 and jumps
    up between 0.90 and 0.91; the sweep down follows the upper branch down to 0.80 and jumps
    down between 0.80 and 0.79. Every one of the 2 x 61 amplitudes equals a harmonic-balance
    solution at the same Omega: measured worst 7.1e-5 relative (bar 1e-3); all period-1."""
    hb, omega, _, coefficients = balance
    up, down = sweeps
    low_fold, high_fold = sorted(fold_frequencies(omega))
    assert low_fold < high_fold < 1.0
    for sweep in (up, down):
        assert np.all(sweep["poincare_spread"] < 1e-6)
        for w, a in zip(sweep["frequency"], sweep["amplitude"]):
            error = min(abs(a - s) / s for s in solutions_at(hb, omega, coefficients, w))
            assert error < 1e-3, (w, a)
    down_ascending = down["amplitude"][::-1]
    differ = FREQUENCIES[np.abs(down_ascending - up["amplitude"]) > 0.02 * up["amplitude"]]
    # hysteresis exactly over the grid points inside the fold interval
    inside = FREQUENCIES[(FREQUENCIES > low_fold) & (FREQUENCIES < high_fold)]
    np.testing.assert_array_equal(differ, inside)
    # up sweep: lower (smallest) solution inside the band, jump up after the high fold
    for w, a_up, a_down in zip(FREQUENCIES, up["amplitude"], down_ascending):
        solutions = sorted(solutions_at(hb, omega, coefficients, w))
        if low_fold < w < high_fold:
            assert len(solutions) == 3
            assert a_up == pytest.approx(solutions[0], rel=1e-3)
            assert a_down == pytest.approx(solutions[2], rel=1e-3)
    # softening: the largest response lies below the linear resonance and loses contact
    peak = int(np.argmax(down["amplitude"]))
    assert down["frequency"][peak] == pytest.approx(low_fold, abs=0.011)
    assert down["gap_fraction"][peak] > 0.1
    assert down["amplitude"][peak] > MEAN_FORCE  # x dips below the edge x = 1


def test_clearance_kernel_matches_python_twin():
    """Compiled and interpreted runs of the same source, through gap crossings: bit-identical
    to round-off."""
    params = clearance_parameters(ZETA, MEAN_FORCE, FORCE_AMPLITUDE, 0.85)
    (_, compiled), (_, interpreted) = (
        simulate_clearance(params, 6, 200, x0=1.3, engine=engine) for engine in ("numba", "python")
    )
    assert np.any(np.abs(compiled[:, 0]) <= 1.0)  # the run crosses into the gap
    np.testing.assert_allclose(compiled, interpreted, rtol=0, atol=1e-13)
