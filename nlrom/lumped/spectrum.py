"""Steady-state spectrum and mesh-force hysteresis of the lumped pair at one speed ([Backside-6DOF]:
PSD with super-harmonics and combination frequencies at a fixed post-resonance speed;
force-displacement loops over one mesh cycle).

The run is :func:`nlrom.lumped.rms_map.steady_run` (settled, then ``measure_periods`` whole mesh
periods on a grid with an integer number of steps per period), so for a periodic response
the mesh harmonics n f_m fall exactly on FFT bins (rectangular window, no leakage):

* one-sided PSD of a = d2 lambda/dt2, S(f) = 2 |A_k|^2 / Delta f (periodogram, (m/s^2)^2/Hz);
* amplitude of each mesh harmonic n f_m (n = 1..``harmonics``), 2 |A_k|;
* the largest other lines (not on a mesh harmonic): sub-harmonics, combination frequencies
  n f_m +- f_i, chaos; each with the nearest combination n f_m + m f_i (|m| <= 1, f_i the
  natural frequencies) for orientation;
* hysteresis over the last mesh cycle: lambda and the normal mesh force F, and the loop area
  W = closed integral F dlambda = integral F lambda' dt over the period (lambda' from the
  state; the trapezoid rule over a whole period of a periodic integrand is spectrally
  accurate). With a constant stiffness the elastic part is conservative
  (continuous at the gap edges), so W equals the mesh-damping dissipation
  integral c_m lambda'^2 dt over the contact time (a test holds this); with k(phi) the
  parametric work adds to it. Back-side contact shows as the loop's second branch ([Backside-6DOF]'s
  "kink").
"""

from __future__ import annotations

import math

import numpy as np

from nlrom.lumped.rms_map import SteadyRun, slowest_decay_rate, steady_run

RPM = 30.0 / math.pi


def steady_spectrum(
    model,
    speed: float,
    measure_periods: int = 64,
    settle_periods: int = 60,
    steps_per_period: int = 40,
    harmonics: int = 20,
    peaks: int = 10,
):
    """(summary, measured run); see the module docstring; ``speed`` in rad/s."""
    run = SteadyRun(
        model, speed, settle_periods, measure_periods, steps_per_period, decay_rate=slowest_decay_rate(model)
    )
    first, result = steady_run(run)
    force, acceleration = result.force_and_acceleration()
    a = acceleration[:-1]  # whole periods
    n = len(a)
    dt = result.time_step
    spectrum = np.fft.rfft(a) / n
    frequencies = np.fft.rfftfreq(n, dt)
    df = frequencies[1]
    psd = 2 * np.abs(spectrum) ** 2 / df
    f_mesh = model.pinion_teeth * speed / (2 * math.pi)
    mesh_bins = [k * measure_periods for k in range(1, harmonics + 1) if k * measure_periods < len(spectrum)]
    mesh_amplitudes = [float(2 * abs(spectrum[k])) for k in mesh_bins]
    limit = min(len(spectrum), (harmonics + 1) * measure_periods)
    magnitude = 2 * np.abs(spectrum[:limit])
    candidates = [
        k
        for k in range(1, limit - 1)
        if k % measure_periods and magnitude[k] >= magnitude[k - 1] and magnitude[k] >= magnitude[k + 1]
    ]
    candidates.sort(key=lambda k: -magnitude[k])
    natural = model.natural_frequencies()
    other = []
    for k in candidates[:peaks]:
        f = float(frequencies[k])
        combos = [
            (abs(f - (h * f_mesh + m * fi)), h, m, i)
            for h in range(0, harmonics + 1)
            for i, fi in enumerate(natural)
            for m in (-1, 1)
        ]
        _, h, m, i = min(combos)
        other.append(
            {
                "frequency_Hz": f,
                "amplitude_m_s2": float(magnitude[k]),
                "nearest_combination": f"{h} f_m {'+' if m > 0 else '-'} f_{i + 1}",
            }
        )
    steps = int(round(1 / (f_mesh * dt)))
    lam, fm = result.dte[-steps - 1 :], force[-steps - 1 :]
    cb, sb = math.cos(model.base_helix_angle), math.sin(model.base_helix_angle)
    st = result.state[-steps - 1 :]
    rate = cb * (st[:, 5] - st[:, 7] + st[:, 9]) + sb * (st[:, 6] - st[:, 8])
    power = fm * rate  # closed integral F dlambda = integral F lambda' dt over one period
    loop_area = float(np.sum(0.5 * (power[1:] + power[:-1])) * dt)
    top = min(len(frequencies), limit)
    return {
        "speed_rpm": speed * RPM,
        "mesh_frequency_Hz": f_mesh,
        "frequency_resolution_Hz": float(df),
        "frequencies_Hz": frequencies[:top].tolist(),
        "psd_m2_s4_per_Hz": psd[:top].tolist(),
        "mesh_harmonics_m_s2": mesh_amplitudes,
        "other_peaks": other,
        "natural_frequencies_Hz": [float(f) for f in natural],
        "gap_edge_crossings": int(first.events + result.events),
        "back_contact_fraction": float(np.mean(result.mode == -1)),
        "gap_fraction": float(np.mean(result.mode == 0)),
        "hysteresis": {"dte_um": (lam * 1e6).tolist(), "force_N": fm.tolist(), "loop_area_J": loop_area},
    }, result
