"""Small studies on the lumped models whose numbers the CLI prints."""
from __future__ import annotations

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
        "back_side": {"mean_N_per_m": back.mean, "peak_to_peak_N_per_m": back.peak_to_peak(samples),
                      "harmonics_N_per_m": [float(a) for a in back.harmonic_amplitudes],
                      "same_as_drive": back == drive},
    }
    if case.lumped.stiffness_source in ("iso6336", "pem"):
        from nlrom.lumped.stiffness import iso6336_mesh_stiffness

        out["iso6336_normal_N_per_m"] = iso6336_mesh_stiffness(case)["normal_N_per_m"]
    return out
