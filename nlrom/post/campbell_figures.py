"""Campbell diagram figure: the coupled modes over the mesh cycle against the mesh harmonics."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nlrom.post.figures import save_figure


def plot_campbell(diagram, folder: Path | str, name: str, peaks: list[dict] | None = None) -> list[Path]:
    """Modes (band min-max over the mesh cycle, mean line, darker the larger their share of the
    static DTE) against the lines f = h z_p n / 60, crossings marked, a run's DTE peaks on top."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    lo, hi = diagram.speed_range_rpm
    speed = np.linspace(lo, hi, 200)
    fig, ax = plt.subplots(figsize=(9, 6))
    f = diagram.frequencies_Hz
    top = 1.25 * diagram.harmonics * diagram.pinion_teeth * hi / 60
    for j in range(f.shape[1]):
        share = min(1.0, abs(diagram.participation[j]) * 2 + 0.15)
        ax.axhspan(f[:, j].min(), f[:, j].max(), color="tab:blue", alpha=0.15 * share + 0.05, lw=0)
        ax.axhline(f[:, j].mean(), color="tab:blue", alpha=share, lw=1.2)
        ax.text(
            hi,
            f[:, j].mean(),
            f" {j + 1}: {f[:, j].mean():.0f} Hz ({100 * diagram.participation[j]:.0f} %)",
            va="center",
            fontsize=7,
        )
    for h in range(1, diagram.harmonics + 1):
        ax.plot(speed, h * diagram.pinion_teeth * speed / 60, color="gray", lw=0.8)
        ax.text(
            speed[-1],
            h * diagram.pinion_teeth * speed[-1] / 60,
            f"h={h}",
            fontsize=7,
            color="gray",
            ha="right",
            va="bottom",
        )
    crossings = diagram.crossings()
    if crossings:
        ax.scatter(
            [c["speed_rpm"] for c in crossings],
            [c["frequency_Hz"] for c in crossings],
            s=14,
            color="tab:red",
            zorder=3,
            label="crossing",
        )
    if peaks:
        ax.scatter(
            [p["speed_rpm"] for p in peaks],
            [p["frequency_Hz"] for p in peaks],
            marker="*",
            s=90,
            color="gold",
            edgecolor="k",
            zorder=4,
            label="run's DTE peaks",
        )
    ax.set_xlim(lo, hi)
    ax.set_ylim(0, top)
    ax.set_xlabel("pinion speed [rpm]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(f"{name}: Campbell diagram, {diagram.torque_Nm:g} N m, {diagram.pinion_drive}-driven pinion")
    if crossings or peaks:
        ax.legend(loc="upper left")
    fig.tight_layout()
    path = folder / f"{name}_campbell_{diagram.torque_Nm:g}Nm.png"
    return [save_figure(fig, path)]
