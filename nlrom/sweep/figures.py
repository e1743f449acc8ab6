"""Figures of a sweep (``nlrom sweep-report``): headline results vs each varied parameter, and
a grid of the points' order spectrograms.

Both read the catalogue (:func:`nlrom.sweep.read_catalogue`) and the result files it names.
The spectrogram of an NL-ROM point is the DTE amplitude of mesh harmonics 1..10 per gear
revolution (``nlrom report``'s); of a lumped run-up, the order-tracked amplitude of
d2 lambda/dt2 at the same harmonics. All panels of a grid share one colour scale.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

#: headline metrics drawn, per study (mesh_cycles is bookkeeping, not a result)
FIGURE_METRICS = {
    "run": ("peak_mean_dte_um", "speed_at_peak_rpm", "peak_p2p_dte_um", "impacts", "contact_loss_steps"),
    "lumped-runup": (
        "peak_acceleration_rms_m_s2",
        "speed_at_peak_acceleration_rpm",
        "peak_amplitude_um",
        "contact_loss_events",
    ),
}
GRID_PAGE = 36


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt, fig, path: Path) -> Path:
    tmp = path.with_name(path.stem + ".partial.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, path)
    return path


def _numeric(values) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _value_text(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def headline_figure(rows: list[dict], attrs: dict, folder: Path, name: str) -> Path:
    """One panel per (headline metric, varied parameter): the metric against that parameter,
    one line per combination of the other parameters; failed points are counted in the title."""
    plt = _pyplot()
    parameters = attrs["parameters"]
    metrics = FIGURE_METRICS[attrs["study"]]
    done = [r for r in rows if r["status"] == "done"]
    fig, axes = plt.subplots(
        len(metrics),
        len(parameters),
        figsize=(4.2 * len(parameters) + 1, 2.4 * len(metrics)),
        squeeze=False,
        sharex="col",
    )
    for j, parameter in enumerate(parameters):
        others = [p for p in parameters if p != parameter]
        values = sorted({r[parameter] for r in rows}, key=lambda v: (str(type(v)), v))
        numeric = _numeric(values)
        position = (lambda v: v) if numeric else (lambda v: values.index(v))
        groups: dict[tuple, list[dict]] = {}
        for r in done:
            groups.setdefault(tuple(r[o] for o in others), []).append(r)
        for i, metric in enumerate(metrics):
            ax = axes[i, j]
            for key, members in groups.items():
                members = sorted(members, key=lambda r: position(r[parameter]))
                label = ", ".join(f"{o} = {_value_text(v)}" for o, v in zip(others, key)) or None
                ax.plot(
                    [position(r[parameter]) for r in members],
                    [r[metric] for r in members],
                    "o-",
                    ms=4,
                    label=label if i == 0 else None,
                )
            if i == len(metrics) - 1:
                ax.set_xlabel(parameter)
                if not numeric:
                    ax.set_xticks(range(len(values)), [_value_text(v) for v in values])
            if j == 0:
                ax.set_ylabel(metric, fontsize=8)
            ax.grid(alpha=0.3)
        if groups and 1 < len(groups) <= 8:
            axes[0, j].legend(fontsize=7)
    failed = sum(r["status"] == "failed" for r in rows)
    fig.suptitle(
        f"{name}: headline results, {len(done)} of {len(rows)} points done" + (f", {failed} failed" if failed else "")
    )
    fig.tight_layout()
    folder.mkdir(parents=True, exist_ok=True)
    return _save(plt, fig, folder / f"{name}_headlines.png")


def _layout(rows: list[dict], parameters: list[str]) -> tuple[int, int, list[tuple[int, int]]]:
    """Grid shape and each row's cell: parameter values on the axes for a two-parameter factorial,
    else a near-square grid in point order."""
    if len(parameters) == 2:
        first = sorted({r[parameters[0]] for r in rows}, key=lambda v: (str(type(v)), v))
        second = sorted({r[parameters[1]] for r in rows}, key=lambda v: (str(type(v)), v))
        cells = [(first.index(r[parameters[0]]), second.index(r[parameters[1]])) for r in rows]
        if len(set(cells)) == len(rows):
            return len(first), len(second), cells
    columns = math.ceil(math.sqrt(len(rows)))
    return math.ceil(len(rows) / columns), columns, [(k // columns, k % columns) for k in range(len(rows))]


def spectrogram_grid(rows: list[dict], attrs: dict, sweep_folder: Path, folder: Path, name: str) -> list[Path]:
    """Grid of the points' mesh-harmonic spectrograms against speed (pages of 36 points)."""
    from nlrom.post.spectrogram import spectrogram

    plt = _pyplot()
    parameters = attrs["parameters"]
    data = {
        r["index"]: spectrogram(sweep_folder / r["result_file"], attrs["study"]) for r in rows if r["status"] == "done"
    }
    top = max([float(np.nanmax(h)) for _, h, _ in data.values() if h.size] + [1e-30])
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    pages = [rows[k : k + GRID_PAGE] for k in range(0, len(rows), GRID_PAGE)]
    for page_number, page in enumerate(pages, start=1):
        n_rows, n_cols, cells = _layout(page, parameters) if len(pages) == 1 else _layout(page, [])
        fig, axes = plt.subplots(
            n_rows, n_cols, figsize=(3.2 * n_cols + 1.2, 2.6 * n_rows + 0.6), squeeze=False, layout="constrained"
        )
        for ax in axes.flat:
            ax.set_visible(False)
        image = None
        for r, (i, j) in zip(page, cells):
            ax = axes[i, j]
            ax.set_visible(True)
            ax.set_title("\n".join(f"{p} = {_value_text(r[p])}" for p in parameters), fontsize=7)
            if r["index"] not in data or not data[r["index"]][1].size:
                ax.text(
                    0.5,
                    0.5,
                    r["status"] if r["status"] != "done" else "too short",
                    ha="center",
                    va="center",
                    transform=ax.transAxes,
                    color="C3" if r["status"] == "failed" else "0.4",
                )
                ax.set_xticks([])
                ax.set_yticks([])
                continue
            speed, harmonics, unit = data[r["index"]]
            lo, hi = float(speed.min()), float(speed.max())
            if len(speed) < 2 or hi - lo < 1e-9:  # one window: a band around its speed
                lo, hi = lo - 5.0, hi + 5.0
                ax.set_xticks([float(speed.mean())])
            image = ax.imshow(
                np.nan_to_num(harmonics.T),
                origin="lower",
                aspect="auto",
                cmap="jet",
                vmin=0.0,
                vmax=top,
                extent=(lo, hi, 0.5, harmonics.shape[1] + 0.5),
                interpolation="nearest",
            )
            if i == n_rows - 1:
                ax.set_xlabel("pinion speed [rpm]", fontsize=7)
            if j == 0:
                ax.set_ylabel("mesh harmonic", fontsize=7)
            ax.tick_params(labelsize=6)
        if image is not None:
            fig.colorbar(image, ax=axes, label=unit, shrink=0.8)
        fig.suptitle(f"{name}: order spectrograms" + (f" ({page_number}/{len(pages)})" if len(pages) > 1 else ""))
        suffix = f"_{page_number}" if len(pages) > 1 else ""
        paths.append(_save(plt, fig, folder / f"{name}_spectrograms{suffix}.png"))
    return paths


def sweep_figures(sweep_folder: Path | str, folder: Path | str | None = None) -> list[Path]:
    """All figures of a sweep folder into ``folder`` (default ``<sweep>/figures``)."""
    from nlrom.io.catalogue import read_catalogue

    sweep_folder = Path(sweep_folder)
    rows, attrs = read_catalogue(sweep_folder)
    folder = Path(folder) if folder is not None else sweep_folder / "figures"
    name = str(attrs["sweep"])
    return [headline_figure(rows, attrs, folder, name)] + spectrogram_grid(rows, attrs, sweep_folder, folder, name)
