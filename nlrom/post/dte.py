"""DTE post-processing of NL-ROM runs: per-revolution metrics, order spectrogram, figures.

Samples are at fixed increments of the pinion angle, so one gear revolution is exactly
z_g S samples (S samples per mesh cycle, the file's ``samples_per_mesh_cycle``) and an FFT per
gear revolution gives orders directly: mesh harmonic h is gear order h z_g.

Mean DTE amplitude ([Bruzzone-NLROM]: "the difference between the mean value of the STE and the mean
value of the DTE, averaged across one full revolution of the gear"): read here as the mean over
the revolution of |DTE(t) - mean(STE)|, the mean distance of the dynamic from the static
transmission error (the literal difference of two means vanishes for any oscillation about the
static curve); the literal mean(STE) - mean(DTE) is reported too (``mean_offset``). Beside it:
the peak-to-peak and RMS (about the revolution's mean) DTE, and the same as the pinion's angular
DTE in microradians (DTE / r_bp), since the paper's unit is uncertain.

This mean DTE amplitude is not the mean of the DTE: a DTE of 5.6 um mean that swings
1.1 um about the static curve has a mean DTE amplitude of about 1.1 um. Text output and figures
call it "mean |DTE - mean STE| per gear revolution"; the JSON keys are ``peak_mean_dte_um``
(kept for files and scripts that read it) and ``peak_mean_abs_dte_minus_mean_ste_um``, beside
``dte_mean_um``, the mean DTE itself. The speeds are the mean speeds of whole gear revolutions,
so the reported speed range is narrower than the manoeuvre's (``manoeuvre_speed_rpm``); a
largest value in the first or last revolution (``peak_at_edge``) may be the edge of a peak that
lies outside the range.

Peaks (:meth:`RunReport.peaks`): the local maxima of the mean DTE amplitude over speed whose
prominence is at least ``PEAK_PROMINENCE`` of the largest; each is named by its dominant mesh
harmonic h (the largest of the revolution's harmonics), its frequency h z_p n / 60, and the
nearest mode of the run's Campbell diagram (stored in the result file).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.signal import find_peaks

from nlrom.errors import NlromInputError
from nlrom.post.figures import save_figure
from nlrom.io.result import open_result

PEAK_PROMINENCE = 0.1  #: a peak stands out of its surroundings by this share of the largest mean DTE
#: the mean DTE amplitude as text output and figures name it (module docstring)
MEAN_DTE_AMPLITUDE = "mean |DTE - mean STE| per gear revolution"


@dataclass(frozen=True)
class RunReport:
    torque_Nm: float
    speed_rpm: np.ndarray  #: (R,) mean pinion speed of each gear revolution
    mean_dte_um: np.ndarray  #: (R,)
    mean_offset_um: np.ndarray  #: (R,) mean(STE) - mean(DTE)
    p2p_dte_um: np.ndarray  #: (R,)
    harmonics_um: np.ndarray  #: (R, H) DTE amplitude of mesh harmonics 1..H
    contact_loss_steps: int
    impacts: int
    mesh_cycles: int
    wall_s: float
    status: str
    rms_dte_um: np.ndarray | None = None  #: (R,) RMS of DTE about the revolution's mean
    revolution_contact_loss: np.ndarray | None = None  #: (R,) bool: a loaded pair opened in (or next to) it
    pinion_teeth: int = 0
    base_radius_pinion_m: float = 0.0
    pinion_drive: str = "speed"
    campbell_modes_Hz: np.ndarray | None = None
    dte_mean_um: np.ndarray | None = None  #: (R,) mean DTE of each gear revolution
    manoeuvre_speed_rpm: tuple[float, float] | None = None  #: pinion speed at the manoeuvre's start and end

    def peaks(self) -> list[dict]:
        """Local maxima of the mean DTE amplitude (module docstring)."""
        if len(self.mean_dte_um) < 3:
            return []
        index, _ = find_peaks(self.mean_dte_um, prominence=PEAK_PROMINENCE * self.mean_dte_um.max())
        out = []
        for r in index:
            h = int(np.nanargmax(self.harmonics_um[r])) + 1
            frequency = h * self.pinion_teeth * self.speed_rpm[r] / 60.0
            modes = self.campbell_modes_Hz
            out.append(
                {
                    "speed_rpm": float(self.speed_rpm[r]),
                    "mean_dte_um": float(self.mean_dte_um[r]),
                    "p2p_dte_um": float(self.p2p_dte_um[r]),
                    "rms_dte_um": float(self.rms_dte_um[r]),
                    "mean_dte_urad": float(self.mean_dte_um[r] / self.base_radius_pinion_m)
                    if self.base_radius_pinion_m
                    else None,
                    "harmonic": h,
                    "frequency_Hz": float(frequency),
                    "nearest_mode_Hz": float(modes[np.argmin(np.abs(modes - frequency))])
                    if modes is not None and len(modes)
                    else None,
                    "contact_loss": bool(self.revolution_contact_loss[r])
                    if self.revolution_contact_loss is not None
                    else None,
                }
            )
        return out

    def summary(self) -> dict:
        peak = int(np.argmax(self.mean_dte_um)) if len(self.mean_dte_um) else 0
        return {
            "torque_Nm": self.torque_Nm,
            "speed_range_rpm": [float(self.speed_rpm.min()), float(self.speed_rpm.max())]
            if len(self.speed_rpm)
            else [],
            "manoeuvre_speed_rpm": list(self.manoeuvre_speed_rpm) if self.manoeuvre_speed_rpm else None,
            "peak_mean_dte_um": float(self.mean_dte_um[peak]) if len(self.mean_dte_um) else 0.0,
            "peak_mean_abs_dte_minus_mean_ste_um": float(self.mean_dte_um[peak]) if len(self.mean_dte_um) else 0.0,
            "peak_at_edge": bool(len(self.mean_dte_um) and peak in (0, len(self.mean_dte_um) - 1)),
            "dte_mean_um": float(self.dte_mean_um.mean())
            if self.dte_mean_um is not None and len(self.dte_mean_um)
            else None,
            "speed_at_peak_rpm": float(self.speed_rpm[peak]) if len(self.speed_rpm) else 0.0,
            "peak_p2p_dte_um": float(self.p2p_dte_um.max()) if len(self.p2p_dte_um) else 0.0,
            "contact_loss_steps": self.contact_loss_steps,
            "impacts": self.impacts,
            "mesh_cycles": self.mesh_cycles,
            "wall_s": self.wall_s,
            "status": self.status,
            "gear_revolutions": int(len(self.speed_rpm)),
            "peak_rms_dte_um": float(self.rms_dte_um.max())
            if self.rms_dte_um is not None and len(self.rms_dte_um)
            else 0.0,
            "peak_mean_dte_urad": float(self.mean_dte_um[peak] / self.base_radius_pinion_m)
            if len(self.mean_dte_um) and self.base_radius_pinion_m
            else None,
            "pinion_drive": self.pinion_drive,
            "peaks": self.peaks(),
        }


def _read_result(path: Path):
    """Attributes and the datasets the report needs, of the run result ``path`` in any readable
    format (:func:`nlrom.io.result.open_result`, which checks every dataset's checksum)."""
    result = open_result(path)
    data = {k: result.read(k) for k in ("dte_m", "ste_m", "speed_rpm", "impacts")}
    data["chunk_end"] = result.read("chunk_end_record")
    data["chunk_loss"] = result.read("chunk_loss_steps")
    return result.attrs, data


def report(path: Path | str, harmonic_count: int = 20) -> RunReport:
    """Metrics of one result file (finished or partial)."""
    attrs, data = _read_result(Path(path))
    dte, ste, speed = data["dte_m"], data["ste_m"], data["speed_rpm"]
    impacts = int(data["impacts"].sum())
    chunk_end, chunk_loss = data["chunk_end"], data["chunk_loss"]
    samples, z_g = int(attrs.get("samples_per_mesh_cycle", attrs["positions"])), int(attrs["gear_teeth"])
    per_rev = z_g * samples
    revs = len(dte) // per_rev
    if revs < 1:
        raise NlromInputError(
            f"{path}: {len(dte)} samples, shorter than one gear revolution ({per_rev}); the "
            "metrics are per gear revolution: run longer (or resume the run)"
        )
    if not np.all(np.isfinite(dte)):
        raise NlromInputError(f"{path}: the DTE holds non-finite values (a diverged run?)")
    shape = (revs, per_rev)
    d = dte[: revs * per_rev].reshape(shape) * 1e6
    s = ste[: revs * per_rev].reshape(shape) * 1e6
    mean_ste = s.mean(axis=1, keepdims=True)
    spectrum = np.abs(np.fft.rfft(d - d.mean(axis=1, keepdims=True), axis=1)) * 2 / per_rev
    orders = np.arange(1, harmonic_count + 1) * z_g
    harmonics = np.where(orders < spectrum.shape[1], spectrum[:, np.minimum(orders, spectrum.shape[1] - 1)], np.nan)
    starts = np.concatenate([[0], chunk_end[:-1]])  # pinion revolutions (chunks, in records) that lost contact
    lossy = [(a, b) for a, b, n in zip(starts, chunk_end, chunk_loss) if n > 0]
    revolution_loss = np.array(
        [any(a < (r + 1) * per_rev and b > r * per_rev for a, b in lossy) for r in range(revs)],
        dtype=bool,
    )
    return RunReport(
        torque_Nm=float(attrs["torque_Nm"]),
        speed_rpm=speed[: revs * per_rev].reshape(shape).mean(axis=1),
        mean_dte_um=np.abs(d - mean_ste).mean(axis=1),
        mean_offset_um=(mean_ste[:, 0] - d.mean(axis=1)),
        p2p_dte_um=np.ptp(d, axis=1),
        harmonics_um=harmonics,
        contact_loss_steps=int(attrs["contact_loss_steps"]),
        impacts=impacts,
        mesh_cycles=len(dte) // samples,
        wall_s=float(attrs["wall_s"]),
        status=str(attrs["status"]),
        rms_dte_um=(d - d.mean(axis=1, keepdims=True)).std(axis=1),
        revolution_contact_loss=revolution_loss,
        pinion_teeth=int(attrs.get("pinion_teeth", 0)),
        base_radius_pinion_m=float(attrs.get("base_radius_pinion_m", 0.0)),
        pinion_drive=str(attrs.get("pinion_drive", "speed")),
        campbell_modes_Hz=np.asarray(attrs["campbell_modes_Hz"]) if "campbell_modes_Hz" in attrs else None,
        dte_mean_um=d.mean(axis=1),
        manoeuvre_speed_rpm=(float(attrs["speed_start_rpm"]), float(attrs["speed_end_rpm"]))
        if "speed_start_rpm" in attrs and "speed_end_rpm" in attrs
        else None,
    )


def plot_report(rep: RunReport, folder: Path | str, name: str) -> list[Path]:
    """Spectrogram of mesh harmonics vs speed above the mean DTE amplitude vs speed ([Bruzzone-NLROM]
    Figs 6-8), written to ``<folder>/<name>_dte.png`` (``name``: the result file's stem, which
    holds the torque of a default result name, ``run_20Nm``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 8), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    h = np.arange(1, rep.harmonics_um.shape[1] + 1)
    if len(rep.speed_rpm) > 1:
        mesh = top.pcolormesh(rep.speed_rpm, h, rep.harmonics_um.T, shading="nearest", cmap="jet")
        fig.colorbar(mesh, ax=top, label="DTE amplitude [um]")
    top.set_ylabel("mesh harmonic")
    top.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    top.set_title(f"{name}: DTE order spectrogram, {rep.torque_Nm:g} N m")
    bottom.plot(rep.speed_rpm, rep.mean_dte_um, label=MEAN_DTE_AMPLITUDE)
    bottom.plot(rep.speed_rpm, rep.p2p_dte_um, lw=0.8, alpha=0.7, label="peak-to-peak DTE")
    bottom.set_xlabel("pinion speed [rpm], mean of each gear revolution")
    bottom.set_ylabel("DTE [um]")
    bottom.legend()
    fig.tight_layout()
    path = folder / f"{name}_dte.png"
    return [save_figure(fig, path)]
