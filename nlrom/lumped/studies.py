"""Small studies on the lumped models whose numbers the CLI prints."""

from __future__ import annotations

import math

from nlrom.case import Case
from nlrom.lumped.stiffness import mesh_stiffness_from_case


def stiffness_summary(case: Case, samples: int = 2048) -> dict:
    """Mean, peak-to-peak and harmonic amplitudes (N/m) of the drive-side mesh stiffness k1
    over one mesh cycle, along the tooth normal, from the case's stiffness source; the same
    for the back side k2."""
    drive, back = mesh_stiffness_from_case(case)
    tau, k = drive.one_cycle(samples)
    out = {
        "mean_N_per_m": drive.mean,
        "peak_to_peak_N_per_m": float(k.max() - k.min()),
        "harmonics_N_per_m": [float(a) for a in drive.harmonic_amplitudes],
        "min_N_per_m": float(k.min()),
        "max_N_per_m": float(k.max()),
        "source": drive.source,
        "direction": "normal to the teeth in the plane of action",
        "back_side": {
            "mean_N_per_m": back.mean,
            "peak_to_peak_N_per_m": back.peak_to_peak(samples),
            "harmonics_N_per_m": [float(a) for a in back.harmonic_amplitudes],
            "same_as_drive": back == drive,
        },
    }
    if case.lumped.stiffness_source in ("iso6336", "pem"):
        from nlrom.stiffness.iso6336 import iso6336_mesh_stiffness

        out["iso6336_normal_N_per_m"] = iso6336_mesh_stiffness(case)["normal_N_per_m"]
    return out


def backlash_study(
    case: Case,
    half_backlash_um=(4.0, 8.0, 10.0, 12.0),
    mesh_mode_rpm: float | None = 7500.0,
    torque: float | None = None,
) -> dict:
    """[Backside-6DOF] backlash study: run-ups for each half backlash b, Model A (k2 = the drive shape
    run backwards and placed by the coast geometry, :func:`coast_geometry_back_side`) and
    Model B (k2 = k1).

    [Backside-6DOF] places its dominant torsional mode at 7500 rpm but gives no masses; with
    ``mesh_mode_rpm`` all masses and inertias are scaled by one factor s so that the highest
    (mesh) mode falls there (all frequencies scale by 1/sqrt(s); the mesh damping ratio is
    kept). ``None`` keeps the case's masses.

    Each b is run up (the paper's manoeuvre) and down (the same ramp backwards): rows in
    ``models`` and ``run_down``, each with the -3 dB ``band_rpm`` and the
    ``contact_loss_band_rpm`` (:meth:`RunUp.contact_loss_band`). ``linear_separation_rpm``
    gives, for both directions, the speed range where the linear pair (b = 0, k2 = k1, the
    same masses) has lambda < 0, i.e. where any backlash model must lose contact first."""
    from nlrom.geometry import pair_geometry
    from nlrom.lumped.model import helical_pair_model
    from nlrom.lumped.runup import run_up
    from nlrom.lumped.stiffness import coast_geometry_back_side

    pair = pair_geometry(case)
    drive, _ = mesh_stiffness_from_case(case, pair)
    back = coast_geometry_back_side(drive, pair)
    base = helical_pair_model(case, torque=torque, drive=drive, back=drive, pair=pair)
    scale = 1.0
    if mesh_mode_rpm is not None:
        target = case.pinion.teeth * mesh_mode_rpm / 60.0
        scale = (float(base.natural_frequencies().max()) / target) ** 2
    scaled = base.with_changes(
        pinion_mass=base.pinion_mass * scale,
        gear_mass=base.gear_mass * scale,
        pinion_inertia=base.pinion_inertia * scale,
        gear_inertia=base.gear_inertia * scale,
    )
    keys = (
        "peak_speed_rpm",
        "band_rpm",
        "contact_loss_band_rpm",
        "peak_amplitude",
        "peak_acceleration_rms_m_s2",
        "contact_loss_events",
        "back_contact_records",
    )
    out = {"half_backlash_um": list(half_backlash_um), "mass_scale": scale, "models": {}, "run_down": {}}
    for label, k2 in (("A", back), ("B", drive)):
        for direction, table in (("up", out["models"]), ("down", out["run_down"])):
            rows = []
            for b in half_backlash_um:
                m = scaled.with_changes(half_backlash=b * 1e-6, back_stiffness=k2)
                s = run_up(case, model=m, direction=direction).summary()
                rows.append({k: s[k] for k in keys})
            table[label] = rows
    linear = scaled.with_changes(half_backlash=0.0, back_stiffness=drive)
    out["linear_separation_rpm"] = {}
    for direction in ("up", "down"):
        r = run_up(case, model=linear, direction=direction).result
        speed = r.pinion_speed[r.dte < 0] * 30.0 / math.pi
        out["linear_separation_rpm"][direction] = [float(speed.min()), float(speed.max())] if speed.size else None
    out["mesh_mode_rpm"] = float(scaled.natural_frequencies().max() * 60.0 / case.pinion.teeth)
    out["back_side_source"] = back.source
    return out
