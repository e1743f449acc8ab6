"""Run-up study of the 6-DOF pair: linear speed ramp, DTE envelope vs speed, resonance band.

[Backside-6DOF]: the pinion speed rises as Omega_0 + alpha t (0 -> 10000 rpm at 500 rad/s^2) and the
response is followed through the resonances. nlrom's envelope is taken per speed bin from the
*dynamic* DTE

    lambda_dyn(t) = lambda(t) - lambda_static(phi(t)),   lambda_static = b + F_load / (cos(beta_b) k1(phi)),

the quasi-static mesh deflection (with constant load the bearings carry the same force, so
this is the exact static DTE at mesh phase phi). Per bin the amplitude is half the peak-to-peak
of lambda_dyn (um); the RMS of d2 lambda/dt2 (m/s^2, the paper's monitored quantity) is kept
beside it. The resonance band is the contiguous speed range around the highest bin where the
envelope stays at or above peak / sqrt(2) (-3 dB).

The **contact-loss band** is the speed range of the nonlinear regime around that peak: the
contiguous bins around the peak bin that hold at least one record out of drive-side contact
(gap or back flank), reported from the first to the last such record (rpm, not rounded to a
bin). Physics ([Backside-6DOF]'s backlash study, docs/validation.md): until the teeth first separate
the trajectory does not depend on b (shifting lambda by b is an exact symmetry of the drive-side
equations), so separation starts where the *linear* response first reaches the static mesh
deflection, the same speed for every backlash; the softening nonlinear branch that follows
ends near the upper speed where the linear response falls below that deflection again. A
run-up therefore enters and leaves the regime at backlash-independent speeds; the backlash
decides how far *below* the entry speed the nonlinear branch survives, which only a run-down
(``direction='down'``: the manoeuvre played backwards, from its end speed at -alpha) reaches
before it jumps down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nlrom.case import Case
from nlrom.errors import NlromInputError
from nlrom.lumped.model import HelicalPairModel, LumpedResult, helical_pair_model, simulate

RPM = 30.0 / math.pi  # rad/s -> rpm


@dataclass(frozen=True)
class SpeedLaw:
    """Pinion speed Omega_0 + alpha t for ``duration`` s (SI)."""

    speed_start: float
    acceleration: float
    duration: float

    @property
    def speed_end(self) -> float:
        return self.speed_start + self.acceleration * self.duration


def speed_law_from_case(case: Case) -> SpeedLaw:
    """The manoeuvre: ``[lumped] speed_acceleration_rad_s2`` overrides the ramp's duration."""
    man = case.manoeuvre
    if man.kind == "constant":
        return SpeedLaw(man.speed_start, 0.0, man.duration)
    rise = man.speed_end - man.speed_start
    alpha = case.lumped.speed_acceleration
    if alpha is None:
        return SpeedLaw(man.speed_start, rise / man.duration, man.duration)
    if alpha <= 0:
        raise NlromInputError(f"{case.path}: [lumped] speed_acceleration_rad_s2 = {alpha:g}: must be > 0 for a ramp")
    return SpeedLaw(man.speed_start, alpha, rise / alpha)


def default_time_step(model: HelicalPairModel, speed_max: float, steps_per_period: int = 50) -> float:
    """dt resolving the highest natural frequency and the mesh period at top speed by
    ``steps_per_period`` steps each."""
    f_max = float(model.natural_frequencies().max())
    f_mesh = model.pinion_teeth * speed_max / (2 * math.pi)
    return 1.0 / (steps_per_period * max(f_max, f_mesh))


@dataclass
class RunUp:
    """Envelope of a run-up: per speed bin, dynamic DTE amplitude (m) and RMS acceleration."""

    result: LumpedResult
    speed_bins_rpm: np.ndarray
    dte_amplitude: np.ndarray
    acceleration_rms: np.ndarray
    dynamic_dte: np.ndarray

    def peak(self) -> dict:
        """Peak bin, -3 dB band around it and the values, in the JSON units."""
        envelope = self.dte_amplitude
        valid = np.isfinite(envelope)
        i = int(np.nanargmax(envelope))
        level = envelope[i] / math.sqrt(2)
        lo = i
        while lo > 0 and valid[lo - 1] and envelope[lo - 1] >= level:
            lo -= 1
        hi = i
        while hi < len(envelope) - 1 and valid[hi + 1] and envelope[hi + 1] >= level:
            hi += 1
        width = self.speed_bins_rpm[1] - self.speed_bins_rpm[0] if len(self.speed_bins_rpm) > 1 else 0.0
        return {
            "peak_speed_rpm": float(self.speed_bins_rpm[i]),
            "band_rpm": [float(self.speed_bins_rpm[lo] - width / 2), float(self.speed_bins_rpm[hi] + width / 2)],
            "peak_amplitude": float(envelope[i] * 1e6),
        }

    def contact_loss_band(self) -> list[float] | None:
        """[first, last] pinion speed (rpm) of the records out of drive-side contact in the
        contiguous run of bins around the envelope peak that lose contact; ``None`` when the
        peak bin keeps contact throughout (see the module docstring)."""
        r = self.result
        speed = r.pinion_speed * RPM
        centres = self.speed_bins_rpm
        if len(centres) < 2:
            return None
        width = centres[1] - centres[0]
        index = np.clip(np.floor((speed - (centres[0] - width / 2)) / width).astype(int), 0, len(centres) - 1)
        lost = r.mode != 1
        lost_bins = np.zeros(len(centres), dtype=bool)
        lost_bins[index[lost]] = True
        i = int(np.nanargmax(self.dte_amplitude))
        if not lost_bins[i]:
            return None
        lo = hi = i
        while lo > 0 and lost_bins[lo - 1]:
            lo -= 1
        while hi < len(centres) - 1 and lost_bins[hi + 1]:
            hi += 1
        sel = speed[lost & (index >= lo) & (index <= hi)]
        return [float(sel.min()), float(sel.max())]

    def summary(self) -> dict:
        r = self.result
        model = r.model
        out = self.peak()
        out.update(
            {
                "amplitude_quantity": "half peak-to-peak of the dynamic DTE lambda - lambda_static(phi) along the "
                "tooth normal, per speed bin",
                "amplitude_unit": "um",
                "band_definition": "contiguous bins around the peak with amplitude >= peak / sqrt(2) (-3 dB)",
                "contact_loss_band_rpm": self.contact_loss_band(),
                "contact_loss_band_definition": "first to last record out of drive-side contact (gap or back flank) "
                "in the contiguous bins around the peak that lose contact; null if "
                "the peak bin keeps contact",
                "sweep_direction": "up" if r.acceleration >= 0 else "down",
                "peak_acceleration_rms_m_s2": float(np.nanmax(self.acceleration_rms)),
                "speed_at_peak_acceleration_rpm": float(self.speed_bins_rpm[int(np.nanargmax(self.acceleration_rms))]),
                "speeds_rpm": [float(s) for s in self.speed_bins_rpm],
                "dte_amplitude_um": [float(a * 1e6) for a in self.dte_amplitude],
                "acceleration_rms_m_s2": [float(a) for a in self.acceleration_rms],
                "natural_frequencies_Hz": [float(f) for f in model.natural_frequencies()],
                "resonance_speeds_rpm": [
                    float(f * 2 * math.pi / model.pinion_teeth * RPM) for f in model.natural_frequencies()
                ],
                "half_backlash_um": model.half_backlash * 1e6,
                "mesh_stiffness_mean_N_per_m": model.drive_stiffness.mean,
                "stiffness_source": model.drive_stiffness.source,
                "torque_Nm": model.pinion_torque,
                "time_step_s": r.time_step,
                "contact_loss_events": r.events,
                "back_contact_records": int(np.count_nonzero(r.mode == -1)),
                "gap_records": int(np.count_nonzero(r.mode == 0)),
            }
        )
        return out


def static_dte(model: HelicalPairModel, phase, acceleration: float = 0.0) -> np.ndarray:
    """lambda_static(phi) = b + F_load / (cos(beta_b) k1(phi))."""
    force = model.load_force(acceleration) / math.cos(model.base_helix_angle)
    return model.half_backlash + force / model.drive_stiffness.evaluate(phase)


def envelope(result: LumpedResult, speed_bins: int = 200) -> RunUp:
    """Bin a run-up by pinion speed (see the module docstring)."""
    model = result.model
    speed = result.pinion_speed
    phase = model.pinion_teeth * (result.speed_start * result.time + 0.5 * result.acceleration * result.time**2)
    dynamic = result.dte - static_dte(model, phase, result.acceleration)
    _, acceleration = result.force_and_acceleration()
    edges = np.linspace(speed.min(), speed.max(), speed_bins + 1)
    index = np.clip(np.searchsorted(edges, speed, side="right") - 1, 0, speed_bins - 1)
    amplitude = np.full(speed_bins, np.nan)
    rms = np.full(speed_bins, np.nan)
    order = np.argsort(index, kind="stable")
    splits = np.searchsorted(index[order], np.arange(speed_bins + 1))
    for b in range(speed_bins):
        sel = order[splits[b] : splits[b + 1]]
        if sel.size >= 2:
            amplitude[b] = 0.5 * (dynamic[sel].max() - dynamic[sel].min())
            rms[b] = math.sqrt(float(np.mean(acceleration[sel] ** 2)))
    centres = 0.5 * (edges[1:] + edges[:-1]) * RPM
    return RunUp(result, centres, amplitude, rms, dynamic)


def run_up(
    case: Case,
    torque: float | None = None,
    half_backlash: float | None = None,
    model: HelicalPairModel | None = None,
    steps_per_period: int = 50,
    time_step: float | None = None,
    speed_bins: int = 200,
    record_every: int = 2,
    engine: str = "numba",
    direction: str = "up",
) -> RunUp:
    """Linear run-up of the case's manoeuvre from the static equilibrium; returns the envelope.

    ``direction='down'`` plays the manoeuvre backwards (from its end speed at -alpha to its
    start speed), the run-down that shows how far the nonlinear branch extends."""
    model = model or helical_pair_model(case, torque=torque, half_backlash=half_backlash)
    law = speed_law_from_case(case)
    if law.acceleration == 0:
        raise NlromInputError(f"{case.path}: [manoeuvre] kind = 'constant': a run-up needs kind = 'ramp'")
    if direction not in ("up", "down"):
        raise NlromInputError(f"run-up direction {direction!r}: allowed 'up' or 'down'")
    dt = time_step or default_time_step(model, max(law.speed_start, law.speed_end), steps_per_period)
    start, acceleration = (
        (law.speed_start, law.acceleration) if direction == "up" else (law.speed_end, -law.acceleration)
    )
    result = simulate(model, law.duration, dt, start, acceleration, record_every=record_every, engine=engine)
    return envelope(result, speed_bins)
