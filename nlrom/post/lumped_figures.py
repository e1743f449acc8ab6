"""Matplotlib figures (Agg) of the lumped studies: run-up envelope and mesh stiffness."""
from __future__ import annotations

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def runup_figure(runup, path) -> None:
    """Dynamic DTE vs speed with its per-bin envelope, and the RMS DTE acceleration."""
    plt = _pyplot()
    result = runup.result
    speed = result.pinion_speed * 30 / np.pi
    peak = runup.peak()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    step = max(1, len(speed) // 200000)
    top.plot(speed[::step], runup.dynamic_dte[::step] * 1e6, lw=0.3, color="0.6", label="dynamic DTE")
    top.plot(runup.speed_bins_rpm, runup.dte_amplitude * 1e6, color="C0", label="envelope (half p-p)")
    top.axvspan(*peak["band_rpm"], color="C1", alpha=0.2, label="-3 dB band")
    top.set_ylabel("DTE - static DTE (um)")
    top.legend(loc="upper left", fontsize=8)
    top.set_title(f"{result.model.name}: run-up, b = {result.model.half_backlash * 1e6:.2f} um, "
                  f"T_p = {result.model.pinion_torque:g} N m")
    bottom.plot(runup.speed_bins_rpm, runup.acceleration_rms, color="C2")
    bottom.set_ylabel("RMS d2 lambda/dt2 (m/s2)")
    bottom.set_xlabel("pinion speed (rpm)")
    fig.tight_layout()
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


def stiffness_figure(case, path) -> None:
    """k1 and k2 over one mesh cycle."""
    from nlrom.lumped.stiffness import mesh_stiffness_from_case

    plt = _pyplot()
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
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)
