"""Order tracking of nlrom.post.spectrogram: the mesh-harmonic amplitudes of a signal with a
rising speed come back exactly over whole mesh cycles (samples even in the mesh phase)."""

import math

import numpy as np
import pytest

from nlrom.post.spectrogram import order_tracked_harmonics


def test_order_tracked_harmonics_recover_the_amplitudes_during_a_run_up():
    phase = 2 * math.pi * (np.arange(150 * 64) + 0.5) / 64  # 150 mesh cycles, 64 samples each
    speed = 1000.0 + 20.0 * np.sqrt(phase)  # any rising speed
    signal = 3.0 * np.cos(phase + 0.4) + 0.5 * np.sin(3 * phase)
    centres, amplitude = order_tracked_harmonics(signal, phase, speed, harmonics=4, windows=30)
    assert amplitude.shape == (len(centres), 4) and len(centres) >= 30 and np.all(np.diff(centres) > 0)
    assert amplitude[:, 0] == pytest.approx(3.0, rel=1e-12)
    assert amplitude[:, 2] == pytest.approx(0.5, rel=1e-12)
    assert np.abs(amplitude[:, [1, 3]]).max() < 1e-12
