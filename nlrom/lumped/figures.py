"""Matplotlib figures (Agg) of the lumped studies: run-up envelope and order spectrogram, mesh
stiffness, RMS map, bifurcation, Lyapunov sweep, amplitude cloud and spectrum."""

from __future__ import annotations

import numpy as np

from nlrom.lumped.stiffness import mesh_stiffness_from_case
from nlrom.post.figures import pyplot, save_figure
from nlrom.post.spectrogram import order_spectrogram


def runup_figure(runup, path) -> None:
    """Dynamic DTE vs speed with its per-bin envelope, and the RMS DTE acceleration."""
    plt = pyplot()
    result = runup.result
    speed = result.pinion_speed * 30 / np.pi
    peak = runup.peak()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    step = max(1, len(speed) // 200000)
    top.plot(speed[::step], runup.dynamic_dte[::step] * 1e6, lw=0.3, color="0.6", label="dynamic DTE")
    top.plot(runup.speed_bins_rpm, runup.dte_amplitude * 1e6, color="C0", label="envelope (half p-p)")
    top.axvspan(*peak["band_rpm"], color="C1", alpha=0.2, label="-3 dB band")
    loss = runup.contact_loss_band()
    if loss is not None:
        for ax in (top, bottom):
            ax.axvline(loss[0], color="C3", lw=0.8, ls="--")
            ax.axvline(loss[1], color="C3", lw=0.8, ls="--", label="contact-loss band" if ax is top else None)
    top.set_ylabel("DTE - static DTE (um)")
    top.legend(loc="upper left", fontsize=8)
    top.set_title(
        f"{result.model.name}: run-{'up' if result.acceleration >= 0 else 'down'}, "
        f"b = {result.model.half_backlash * 1e6:.2f} um, "
        f"T_p = {result.model.pinion_torque:g} N m"
    )
    bottom.plot(runup.speed_bins_rpm, runup.acceleration_rms, color="C2")
    bottom.set_ylabel("RMS d2 lambda/dt2 (m/s2)")
    bottom.set_xlabel("pinion speed (rpm)")
    fig.tight_layout()
    save_figure(fig, path)


def stiffness_figure(case, path) -> None:
    """k1 and k2 over one mesh cycle."""
    plt = pyplot()
    drive, back = mesh_stiffness_from_case(case)
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, stiffness in (("drive k1", drive), ("back k2", back)):
        tau, k = stiffness.one_cycle(512)
        ax.plot(tau, k / 1e9, label=label, ls="-" if label.startswith("drive") else "--")
    ax.set_xlabel("mesh cycle tau")
    ax.set_ylabel("mesh stiffness (1e9 N/m)")
    ax.set_title(f"{case.name}: {drive.source}")
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path)


def rms_map_figure(summary: dict, path) -> None:
    """RMS of d2 lambda/dt2 vs speed per torque, with the primary and super-harmonic speeds
    of the mode with the largest mesh-energy share."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for torque, values in summary["rms"].items():
        ax.plot(summary["speeds_rpm"], values, marker=".", label=f"{torque} N m")
    shares = np.asarray(summary["mesh_energy_shares"])
    mode = int(np.argmax(shares))
    lo, hi = min(summary["speeds_rpm"]), max(summary["speeds_rpm"])
    for order, speeds in summary["resonance_speeds_rpm"].items():
        for i, s in enumerate(speeds):
            if lo <= s <= hi and (i == mode or shares[i] > 0.05):
                ax.axvline(s, color="0.7", ls=":", lw=0.8)
                ax.text(
                    s,
                    ax.get_ylim()[1] * 0.95,
                    f"f{i + 1}/{order}" if order != "1" else f"f{i + 1}",
                    fontsize=7,
                    ha="center",
                    color="0.4",
                )
    ax.set_xlabel("pinion speed (rpm)")
    ax.set_ylabel("RMS a (m/s2)")
    ax.set_title(f"RMS line-of-action acceleration, excitation: {summary.get('excitation', 'stiffness')}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def bifurcation_figure(summary: dict, path) -> None:
    """Poincare samples (once per mesh period) vs Omega_h."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for omega, samples in zip(summary["omega"], summary["samples"]):
        ax.plot(np.full(len(samples), omega), samples, ",k", ms=1)
    ax.set_xlabel("Omega_h")
    ax.set_ylabel(summary.get("observable", "DTE"))
    ax.set_title("bifurcation diagram (Poincare section once per mesh period)")
    fig.tight_layout()
    save_figure(fig, path)


def lyapunov_figure(summary: dict, path) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(summary["omega"], summary["largest_exponent"], ".-")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("Omega_h")
    ax.set_ylabel(f"largest exponent ({summary.get('exponent_unit', '')})")
    fig.tight_layout()
    save_figure(fig, path)


def cloud_figure(summary: dict, path) -> None:
    """Amplitude over (Omega_h, stiffness fluctuation)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    omega, k = np.asarray(summary["omega"]), np.asarray(summary["stiffness_fluctuation"])
    mesh = ax.pcolormesh(omega, k, np.asarray(summary["amplitude"]), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=f"amplitude ({summary.get('observable', '')})")
    ax.set_xlabel("Omega_h")
    ax.set_ylabel("stiffness fluctuation k_k")
    ax.set_title("maximum-amplitude cloud")
    fig.tight_layout()
    save_figure(fig, path)


def spectrum_figure(summary: dict, path) -> None:
    """PSD of d2 lambda/dt2 with the mesh harmonics marked, and the mesh force vs DTE loop
    over one mesh cycle."""
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [2, 1]})
    f = np.asarray(summary["frequencies_Hz"])
    psd = np.asarray(summary["psd_m2_s4_per_Hz"])
    left.semilogy(f[1:] / 1e3, psd[1:] + 1e-300, lw=0.7)
    for n in range(1, len(summary["mesh_harmonics_m_s2"]) + 1):
        left.axvline(n * summary["mesh_frequency_Hz"] / 1e3, color="0.8", lw=0.5, ls=":")
    left.set_xlabel("frequency (kHz); dotted: n f_m")
    left.set_ylabel("PSD of a ((m/s2)^2/Hz)")
    left.set_title(f"{summary['speed_rpm']:.0f} rpm, f_m = {summary['mesh_frequency_Hz']:.0f} Hz")
    loop = summary["hysteresis"]
    right.plot(loop["dte_um"], np.asarray(loop["force_N"]) / 1e3)
    right.set_xlabel("DTE lambda (um)")
    right.set_ylabel("mesh force (kN)")
    right.set_title(f"one mesh cycle, loop {loop['loop_area_J']:.3g} J")
    fig.tight_layout()
    save_figure(fig, path)


def runup_spectrogram_figure(runup, path) -> None:
    """Order spectrogram of the simulated d2 lambda/dt2 of a run-up ([Backside-6DOF]'s STFT)."""
    result = runup.result
    _, acceleration = result.force_and_acceleration()
    fig = order_spectrogram(
        result.time,
        acceleration,
        result.pinion_speed,
        result.model.pinion_teeth,
        f"{result.model.name}: order spectrogram of the simulated DTE acceleration",
    )
    save_figure(fig, path)
