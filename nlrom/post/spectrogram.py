"""Spectrograms of both model families: the order-tracked mesh harmonics of a signal, the
spectrogram of a finished sweep point (an NL-ROM run or a lumped run-up), and the STFT order
spectrogram figure that simulated run-ups and encoder measurements share."""

from __future__ import annotations

import math

import numpy as np

from nlrom.io.lumped import open_lumped_result
from nlrom.post.dte import report
from nlrom.post.figures import pyplot

SPECTRUM_HARMONICS = 10


def order_tracked_harmonics(signal, mesh_phase, speed, harmonics: int = SPECTRUM_HARMONICS, windows: int = 60):
    """Amplitudes of mesh harmonics 1..H of ``signal`` in windows of whole mesh cycles.

    A_h = 2 |mean_window(x e^{-i h phi})| with phi(t) the mesh phase: exact for an integer number
    of cycles per window (order tracking, no leakage while the speed rises). Returns the mean
    ``speed`` of each window (W,) and the (W, H) amplitudes; the incomplete last window is dropped."""
    mesh_phase = np.asarray(mesh_phase, dtype=float)
    cycles = int(mesh_phase[-1] // (2 * math.pi)) if mesh_phase.size else 0
    per_window = max(1, cycles // windows)
    count = cycles // per_window
    window = (mesh_phase // (2 * math.pi * per_window)).astype(np.int64)
    keep = (window >= 0) & (window < count)
    window, x, phi = window[keep], np.asarray(signal, dtype=float)[keep], mesh_phase[keep]
    samples = np.maximum(np.bincount(window, minlength=count).astype(float), 1)
    amplitude = np.zeros((count, harmonics))
    for h in range(1, harmonics + 1):
        z = x * np.exp(-1j * h * phi)
        amplitude[:, h - 1] = (
            2
            * np.hypot(np.bincount(window, z.real, minlength=count), np.bincount(window, z.imag, minlength=count))
            / samples
        )
    return np.bincount(window, np.asarray(speed, dtype=float)[keep], minlength=count) / samples, amplitude


def spectrogram(path, study: str) -> tuple[np.ndarray, np.ndarray, str]:
    """(speed_rpm (R,), mesh-harmonic amplitudes (R, H), unit) of a finished sweep point: the
    DTE harmonics of an NL-ROM result (:func:`nlrom.post.dte.report`) or the order-tracked
    harmonics a lumped run-up point stores (``spectrogram/*``, :func:`order_tracked_harmonics`)."""
    if study == "run":
        rep = report(path, harmonic_count=SPECTRUM_HARMONICS)
        return rep.speed_rpm, rep.harmonics_um, "DTE [um]"
    result = open_lumped_result(path)
    return result.read("spectrogram/speed_rpm"), result.read("spectrogram/harmonics_m_s2"), "d2 lambda/dt2 [m/s2]"


def order_spectrogram(time, signal, pinion_speed, pinion_teeth, title):
    """Figure: STFT magnitude of ``signal`` (uniform ``time``) against pinion speed (or time
    when the speed does not rise) and order = f / (Omega_p / 2 pi); mesh orders k z_p dotted.
    Shared by simulated run-ups and encoder measurements, so the two read alike."""
    from scipy.signal import spectrogram

    plt = pyplot()
    rate = 1.0 / float(np.mean(np.diff(time)))
    nperseg = int(min(len(time) // 8, max(256, 2 ** int(math.log2(rate / 50.0)))))
    nperseg = max(nperseg, 16)
    f, t, power = spectrogram(
        signal, fs=rate, nperseg=nperseg, noverlap=nperseg // 2, scaling="spectrum", mode="magnitude"
    )
    fig, ax = plt.subplots(figsize=(9, 4.5))
    shaft = np.interp(t + time[0], time, pinion_speed) / (2 * math.pi)
    orders = f[None, :] / np.maximum(shaft[:, None], 1e-9)
    by_speed = len(shaft) > 1 and bool(np.all(np.diff(shaft) > 0))
    axis = shaft * 60 if by_speed else t + time[0]
    x = np.repeat(axis[:, None], len(f), axis=1)
    mesh = ax.pcolormesh(x, orders, 20 * np.log10(power.T + 1e-30), shading="gouraud", cmap="viridis")
    ax.set_ylim(0, 4 * pinion_teeth if pinion_teeth else float(np.nanmax(orders)))
    if pinion_teeth:
        for k in (1, 2, 3):
            ax.axhline(k * pinion_teeth, color="w", lw=0.6, ls=":")
    fig.colorbar(mesh, ax=ax, label="acceleration (dB re 1 m/s2)")
    ax.set_xlabel("pinion speed (rpm)" if by_speed else "time (s)")
    ax.set_ylabel("order (per pinion revolution)")
    ax.set_title(title)
    fig.tight_layout()
    return fig
