"""Sensitivity of the hcr_spur coupled modes to what [Bruzzone-NLROM] does not give: bearing stiffness,
the gear's bore and hub, the rims (docs/validation.md, "[Bruzzone-NLROM]").

    python tools/boundary_sensitivity.py [--positions 8] [--png DIR] [--mesh-dir DIR]

For each variant: the ROM (cached by its inputs), the Campbell diagram of a torque-driven run at
15 N m, the mesh mode (the mode with the largest share of the static DTE) and where mesh
harmonics 2, 3, 4 meet it; for bearings also the lowest coupled modes. Prints a table and draws
the coupled modes against the bearing stiffness.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nlrom.case import load_case  # noqa: E402
from nlrom.dynamics.run import run_campbell  # noqa: E402
from nlrom.reduction.rom import reduced_model  # noqa: E402

BEARINGS_N_PER_M = (1e7, 3e7, 1e8, 3e8, 1e9, 3e9, 1e10)


def variants(case):
    """(label, case) of every variant; the paper's model (hubs held) first."""
    out = [("seed model: hubs held (bores tied to fixed centres)", case)]
    for k in BEARINGS_N_PER_M:
        bearings = {
            "lumped.pinion_radial_bearing_stiffness_N_per_m": k,
            "lumped.gear_radial_bearing_stiffness_N_per_m": k,
        }
        out.append((f"bearings {k:.0e} N/m", case.with_values(bearings | {"rom.hub": "bearing"})))
    for bore, hub in ((30.0, 50.0), (60.0, 90.0)):
        gear = case.with_values({"gear.bore_diameter_mm": bore, "gear.hub_diameter_mm": hub})
        out.append((f"gear bore {bore:g} / hub {hub:g} mm (case: 40 / 70)", gear))
    for rim in (6.0, 12.0):
        out.append((f"gear rim {rim:g} mm (case: 9)", case.with_values({"gear.rim_thickness_mm": rim})))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--positions", type=int, default=8)
    parser.add_argument("--png", type=Path, default=None)
    parser.add_argument("--mesh-dir", type=Path, default=ROOT / "meshes")
    args = parser.parse_args()
    base = load_case(ROOT / "cases" / "hcr_spur.toml")
    base = base.with_values({"rom.positions_per_mesh": args.positions})
    print(
        f"machine: {platform.machine()}, Python {platform.python_version()}; {args.positions} positions, 15 N m, "
        "torque-driven pinion"
    )
    bearing_modes = []
    for label, case in variants(base):
        start = time.perf_counter()
        rom, _ = reduced_model(case, args.positions, args.mesh_dir)
        diagram = run_campbell(case, rom, 15.0, 4)
        means = diagram.frequencies_Hz.mean(axis=0)
        mesh = int(np.argmax(diagram.participation))
        crossings = {h: 60 * means[mesh] / (h * case.pinion.teeth) for h in (2, 3, 4)}
        print(
            f"{label:55s} mesh mode {means[mesh]:7.1f} Hz ({100 * diagram.participation[mesh]:.0f} % of the "
            f"static DTE); h = 2, 3, 4 at {crossings[2]:.0f}, {crossings[3]:.0f}, {crossings[4]:.0f} rpm; "
            f"lowest modes {', '.join(f'{f:.0f}' for f in means[:4])} Hz ({time.perf_counter() - start:.0f} s)"
        )
        if case.rom.hub == "bearing":  # the lowest six (fewer when the diagram stops below six)
            pad = np.full(6, np.nan)
            bearing_modes.append(
                (
                    case.lumped.gear_radial_bearing_stiffness,
                    np.concatenate([means, pad])[:6],
                    np.concatenate([diagram.participation, pad])[:6],
                )
            )
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        args.png.mkdir(parents=True, exist_ok=True)
        fig, ax = plt.subplots(figsize=(8, 5))
        k = np.array([b[0] for b in bearing_modes])
        modes = np.array([b[1] for b in bearing_modes])
        share = np.array([b[2] for b in bearing_modes])
        for j in range(modes.shape[1]):
            ax.plot(k, modes[:, j], "-", color="0.6", lw=0.8)
            ax.scatter(k, modes[:, j], s=12 + 200 * np.abs(share[:, j]), color="tab:blue", zorder=3)
        ax.set_xscale("log")
        ax.set_xlabel("radial bearing stiffness of both hubs [N/m] (not given by [Bruzzone-NLROM])")
        ax.set_ylabel("coupled mode [Hz]")
        ax.set_title(
            "hcr_spur, torque-driven pinion, 15 N m: coupled modes vs bearing stiffness\n"
            "(marker size: share of the static DTE)"
        )
        fig.tight_layout()
        path = args.png / "hcr_spur_modes_vs_bearing_stiffness.png"
        fig.savefig(path, dpi=110)
        print(path)


if __name__ == "__main__":
    main()
