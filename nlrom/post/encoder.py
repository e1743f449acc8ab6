"""Measured DTE from two shaft encoders ([Backside-6DOF], test procedure).

Input: a CSV file with a header and three columns, the sample time and the two shaft angles:
``time_s, pinion_angle_rad, gear_angle_rad`` (``_deg`` angles are accepted; angles may wrap
at 2 pi, they are unwrapped). Both angles count positive in the shaft's own sense of rotation.

Processing ([Backside-6DOF]):

* DTE lambda_exp(t) = R_p theta_p(t) - R_g theta_g(t) (base radii; transverse, along the line
  of action). It holds the quasi-static transmission error (run-out and errors at low shaft
  orders, a constant offset, a drift from radii that do not match the encoder scales exactly)
  and the dynamic part.
* Dynamic part lambda_dyn: zero-phase Butterworth high-pass (``highpass_hz``, order 4, run
  forward and backward: no phase shift, the amplitude response squared).
* Acceleration d2 lambda_dyn / dt2 by double differentiation: second-order central
  differences on the uniform time grid (one-sided at the ends), optionally after a zero-phase
  low-pass (``lowpass_hz``) because differentiation amplifies the encoder noise by omega^2.
* Pinion speed Omega_p = d theta_p / dt (central differences, smoothed over ``speed_window``
  samples); orders = frequency / (Omega_p / 2 pi); the mesh order is z_p.
* Envelope per speed bin: half the peak-to-peak of lambda_dyn and the RMS acceleration, as for
  a simulated run-up (:mod:`nlrom.lumped.runup`), so the two can be overlaid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nlrom.errors import NlromInputError

RPM = 30.0 / math.pi
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}


@dataclass
class EncoderRecord:
    time: np.ndarray
    pinion_angle: np.ndarray  # rad, unwrapped
    gear_angle: np.ndarray


def read_encoder_csv(path) -> EncoderRecord:
    """Read ``time_s, pinion_angle_{rad|deg}, gear_angle_{rad|deg}`` (header names may carry
    any prefix ending in these suffixes; columns are matched by 'time', 'pinion', 'gear')."""
    path = str(path)
    try:
        with open(path) as handle:
            header = handle.readline().strip()
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as err:
        raise NlromInputError(f"{path}: cannot read the encoder CSV: {err}") from None
    names = [h.strip().lower() for h in header.split(",")]

    def column(word):
        hits = [i for i, n in enumerate(names) if word in n]
        if len(hits) != 1:
            raise NlromInputError(
                f"{path}: header {header!r}: need exactly one column named like '{word}...'; "
                "allowed: time_s, pinion_angle_rad|deg, gear_angle_rad|deg"
            )
        return hits[0]

    it, ip, ig = column("time"), column("pinion"), column("gear")
    if data.shape[1] != len(names):
        raise NlromInputError(f"{path}: {data.shape[1]} values per row but {len(names)} header names")
    if not names[it].endswith("_s"):
        raise NlromInputError(f"{path}: column {names[it]!r}: the time must be in seconds (suffix _s)")
    scale = []
    for i in (ip, ig):
        unit = names[i].rsplit("_", 1)[-1]
        if unit not in ANGLE_UNITS:
            raise NlromInputError(f"{path}: column {names[i]!r}: angle unit suffix must be _rad or _deg")
        scale.append(ANGLE_UNITS[unit])
    time = data[:, it]
    if len(time) < 64:
        raise NlromInputError(f"{path}: {len(time)} samples; allowed: at least 64")
    if not np.all(np.isfinite(data)):
        raise NlromInputError(f"{path}: non-numeric or infinite values")
    step = np.diff(time)
    if not np.all(step > 0) or np.ptp(step) > 1e-6 * step.mean():
        raise NlromInputError(f"{path}: the time column must rise with a uniform step (resample first)")
    pinion = np.unwrap(data[:, ip] * scale[0])
    gear = np.unwrap(data[:, ig] * scale[1])
    return EncoderRecord(time, pinion, gear)


def _butter(kind, cutoff, rate, order=4):
    from scipy.signal import butter

    nyquist = 0.5 * rate
    if not 0 < cutoff < nyquist:
        raise NlromInputError(f"{kind}-pass cutoff {cutoff:g} Hz: allowed: 0 < f < Nyquist {nyquist:g} Hz")
    return butter(order, cutoff / nyquist, btype=kind, output="sos")


def second_derivative(signal: np.ndarray, dt: float) -> np.ndarray:
    """(x_{i+1} - 2 x_i + x_{i-1}) / dt^2 inside, second-order one-sided at the ends."""
    out = np.empty_like(signal)
    out[1:-1] = (signal[2:] - 2 * signal[1:-1] + signal[:-2]) / dt**2
    out[0] = (2 * signal[0] - 5 * signal[1] + 4 * signal[2] - signal[3]) / dt**2
    out[-1] = (2 * signal[-1] - 5 * signal[-2] + 4 * signal[-3] - signal[-4]) / dt**2
    return out


@dataclass
class EncoderAnalysis:
    time: np.ndarray
    dte: np.ndarray  #: lambda_exp (m)
    dynamic_dte: np.ndarray  #: high-passed (m)
    acceleration: np.ndarray  #: d2 lambda_dyn / dt2 (m/s^2)
    pinion_speed: np.ndarray  #: rad/s
    sample_rate: float
    pinion_teeth: int | None
    highpass_hz: float
    speed_bins_rpm: np.ndarray
    dte_amplitude: np.ndarray
    acceleration_rms: np.ndarray

    def dominant_component(self) -> dict:
        """Largest spectral line of lambda_dyn: the peak bin of the Hann-windowed FFT, then the
        maximum of the windowed DTFT |sum w x exp(-i omega t)| by golden-section search within
        +-1 bin (no scalloping loss); amplitude 2 |X(omega)| / sum w."""
        x = self.dynamic_dte
        n = len(x)
        window = np.hanning(n)
        xw = x * window
        spectrum = np.abs(np.fft.rfft(xw))
        k = int(np.argmax(spectrum[1:-1])) + 1
        index = np.arange(n)

        def magnitude(bin_position):
            return abs(np.dot(xw, np.exp(-2j * math.pi * bin_position * index / n)))

        lo, hi = k - 1.0, k + 1.0
        golden = (math.sqrt(5) - 1) / 2
        a, b = hi - golden * (hi - lo), lo + golden * (hi - lo)
        fa, fb = magnitude(a), magnitude(b)
        for _ in range(40):
            if fa < fb:
                lo, a, fa = a, b, fb
                b = lo + golden * (hi - lo)
                fb = magnitude(b)
            else:
                hi, b, fb = b, a, fa
                a = hi - golden * (hi - lo)
                fa = magnitude(a)
        position = 0.5 * (lo + hi)
        frequency = position * self.sample_rate / n
        amplitude = 2 * magnitude(position) / window.sum()
        out = {"frequency_Hz": frequency, "amplitude_m": amplitude}
        if self.pinion_teeth:
            shaft = float(np.median(self.pinion_speed)) / (2 * math.pi)
            out["order"] = frequency / shaft
        return out

    def summary(self) -> dict:
        dominant = self.dominant_component()
        out = {
            "samples": int(len(self.time)),
            "duration_s": float(self.time[-1] - self.time[0]),
            "sample_rate_Hz": self.sample_rate,
            "highpass_Hz": self.highpass_hz,
            "speed_range_rpm": [float(self.pinion_speed.min() * RPM), float(self.pinion_speed.max() * RPM)],
            "dte_mean_um": float(self.dte.mean() * 1e6),
            "dte_dynamic_rms_um": float(np.sqrt(np.mean(self.dynamic_dte**2)) * 1e6),
            "acceleration_rms_m_s2": float(np.sqrt(np.mean(self.acceleration**2))),
            "dominant_frequency_Hz": dominant["frequency_Hz"],
            "dominant_amplitude_um": dominant["amplitude_m"] * 1e6,
            "speeds_rpm": [float(s) for s in self.speed_bins_rpm],
            "dte_amplitude_um": [float(a * 1e6) for a in self.dte_amplitude],
            "acceleration_rms_per_bin_m_s2": [float(a) for a in self.acceleration_rms],
        }
        if "order" in dominant:
            out["dominant_order"] = dominant["order"]
            out["mesh_order"] = self.pinion_teeth
        return out


def analyse_encoders(
    record: EncoderRecord,
    pinion_base_radius: float,
    gear_base_radius: float,
    pinion_teeth: int | None = None,
    highpass_hz: float = 100.0,
    lowpass_hz: float | None = None,
    speed_bins: int = 50,
    speed_window: int = 31,
) -> EncoderAnalysis:
    """The processing chain of the module docstring."""
    from scipy.signal import sosfiltfilt

    if not (pinion_base_radius > 0 and gear_base_radius > 0):
        raise NlromInputError("base radii: allowed: > 0")
    t = record.time
    dt = float(np.mean(np.diff(t)))
    rate = 1.0 / dt
    dte = pinion_base_radius * record.pinion_angle - gear_base_radius * record.gear_angle
    dynamic = sosfiltfilt(_butter("high", highpass_hz, rate), dte)
    smooth = dynamic if lowpass_hz is None else sosfiltfilt(_butter("low", lowpass_hz, rate), dynamic)
    acceleration = second_derivative(smooth, dt)
    speed = np.gradient(record.pinion_angle, dt)
    if speed_window > 1:
        kernel = np.ones(speed_window) / speed_window
        speed = np.convolve(np.pad(speed, speed_window // 2, mode="edge"), kernel, mode="valid")
    lo, hi = float(speed.min()), float(speed.max())
    bins = max(1, speed_bins if hi - lo > 1e-6 * max(abs(hi), 1.0) else 1)
    edges = np.linspace(lo, hi if hi > lo else lo + 1.0, bins + 1)
    index = np.clip(np.searchsorted(edges, speed, side="right") - 1, 0, bins - 1)
    amplitude, rms = np.full(bins, np.nan), np.full(bins, np.nan)
    for b in range(bins):
        sel = index == b
        if np.count_nonzero(sel) >= 2:
            amplitude[b] = 0.5 * float(np.ptp(dynamic[sel]))
            rms[b] = math.sqrt(float(np.mean(acceleration[sel] ** 2)))
    centres = 0.5 * (edges[1:] + edges[:-1]) * RPM
    return EncoderAnalysis(
        t, dte, dynamic, acceleration, speed, rate, pinion_teeth, highpass_hz, centres, amplitude, rms
    )


def encoder_figures(analysis: EncoderAnalysis, stem, overlay: dict | None = None) -> list:
    """Two PNGs: ``<stem>_envelope.png`` (dynamic DTE and its envelope, RMS acceleration vs
    speed, with an optional simulated run-up overlaid: the ``--json`` of ``nlrom lumped
    --study runup``) and ``<stem>_spectrogram.png`` (order spectrogram of the acceleration).
    Returns [(temporary path, final path)] written by the caller's rename."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from nlrom.post.spectrogram import order_spectrogram

    written = []
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    speed_rpm = analysis.pinion_speed * RPM
    step = max(1, len(speed_rpm) // 200000)
    top.plot(speed_rpm[::step], analysis.dynamic_dte[::step] * 1e6, lw=0.3, color="0.6", label="measured dynamic DTE")
    top.plot(analysis.speed_bins_rpm, analysis.dte_amplitude * 1e6, color="C0", label="measured envelope (half p-p)")
    bottom.plot(analysis.speed_bins_rpm, analysis.acceleration_rms, color="C2", label="measured")
    if overlay:
        if "speeds_rpm" in overlay and "dte_amplitude_um" in overlay:
            top.plot(
                overlay["speeds_rpm"], overlay["dte_amplitude_um"], color="C3", ls="--", label="simulated envelope"
            )
        if (
            "speeds_rpm" in overlay
            and "acceleration_rms_m_s2" in overlay
            and isinstance(overlay["acceleration_rms_m_s2"], list)
        ):
            bottom.plot(overlay["speeds_rpm"], overlay["acceleration_rms_m_s2"], color="C3", ls="--", label="simulated")
    top.set_ylabel("DTE (um)")
    top.legend(fontsize=8, loc="upper left")
    bottom.set_ylabel("RMS d2 lambda/dt2 (m/s2)")
    bottom.set_xlabel("pinion speed (rpm)")
    bottom.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    written.append(_save(fig, plt, f"{stem}_envelope.png"))

    fig = order_spectrogram(
        analysis.time,
        analysis.acceleration,
        analysis.pinion_speed,
        analysis.pinion_teeth,
        "order spectrogram of the measured DTE acceleration",
    )
    written.append(_save(fig, plt, f"{stem}_spectrogram.png"))
    return written


def _save(fig, plt, target):
    import os
    import tempfile
    from pathlib import Path

    target = Path(target)
    fd, temporary = tempfile.mkstemp(suffix=".png", dir=target.parent, prefix=".partial_")
    os.close(fd)
    try:
        fig.savefig(temporary, dpi=110, format="png")
        plt.close(fig)
    except BaseException:
        os.remove(temporary)
        raise
    return temporary, str(target)
