"""NASA gear-noise rig validation: nlrom's dynamic tooth load against the measured traces of
NASA TM-103232 Fig. 7 (cases/nasa_rig_28.toml, cases/validation/nasa_rig_28/).

    python tools/validate_nasa_rig.py [--png DIR] [--json FILE] [--no-band] [--no-sweep]

For each of the four test conditions, a settled constant-speed run (``[manoeuvre] kind =
"constant"``) of the case's NL-ROM, its tooth load over the last gear revolution against the
driven gear's roll angle, and a table of peak load over static (T / r_b), peak roll angle and
zero-force intervals, measured beside predicted. The band: the same runs with each assumed
value at the ends of its plausible range (mesh damping ratio 0.01 and 0.05, output shaft
stiffness x 0.5 and x 2, bores of 3/4 and 1 1/4 in, both shafts on radial supports of 5e7 and
2e8 N/m instead of held hubs: the last two rebuild the ROM); each band edge is the least and the
largest over those runs. The sweep: the dynamic factor K_v (largest mesh force over T / r_b) of
settled constant-speed runs from 1000 to 6500 rpm at each test torque, with the Campbell
crossings of the first mesh harmonics. Prints the table and the wall time of every run.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from nlrom.post.tooth_load import ZERO_FORCE_SHARE, zero_force_intervals

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "nasa_rig_28.toml"
MEASURED = ROOT / "cases" / "validation" / "nasa_rig_28"
#: (label, pinion rpm, pinion torque N m): TM-103232 Fig. 7
CONDITIONS = (("a", 2000.0, 33.73), ("b", 4000.0, 11.48), ("c", 6000.0, 33.73), ("d", 6000.0, 67.46))
RECORDED_GEAR_REVOLUTIONS = 2
#: the assumed values and the ends of their plausible ranges (docs/validation.md gives the reasons):
#: (name, section, key, value); "pinion+gear" keys change both bodies, "rom" ones rebuild the ROM
BAND = (  #: (label, kind, case-file key, value in the key's unit; for "driveline" a factor on the case's)
    ("mesh damping ratio 0.01", "dynamics", "mesh_damping_ratio", 0.01),
    ("mesh damping ratio 0.05", "dynamics", "mesh_damping_ratio", 0.05),
    ("output shaft x 0.5", "driveline", "output_shaft_stiffness_Nm_per_rad", 0.5),
    ("output shaft x 2", "driveline", "output_shaft_stiffness_Nm_per_rad", 2.0),
    ("bores 19.05 mm", "pinion+gear", "bore_diameter_mm", 19.05),
    ("bores 31.75 mm", "pinion+gear", "bore_diameter_mm", 31.75),
    ("shafts on bearings 5e7 N/m", "bearing", "radial_bearing_stiffness_N_per_m", 5e7),
    ("shafts on bearings 2e8 N/m", "bearing", "radial_bearing_stiffness_N_per_m", 2e8),
)
SWEEP_RPM = np.arange(1000.0, 6501.0, 250.0)  #: settled constant-speed runs of the K_v curve
SWEEP_SETTLE_MAX = 40  #: gear revolutions each sweep point settles for at most
CROSSING_PARTICIPATION = 0.05  #: crossings drawn: modes with at least this share of the static DTE


def measured(label: str) -> tuple[np.ndarray, np.ndarray]:
    """(roll_deg, force_N) of the digitised trace of TM-103232 Fig. 7(label)."""
    lines = (MEASURED / f"measured_7{label}.csv").read_text().splitlines()
    rows = [line.split(",") for line in lines if line and not line.startswith("#")]
    assert rows[0] == ["roll_deg", "force_N"], rows[0]
    values = np.array(rows[1:], dtype=float)
    return values[:, 0], values[:, 1]


def intervals(roll: np.ndarray, force: np.ndarray, threshold: float) -> list[list[float]]:
    order = np.argsort(roll)
    return zero_force_intervals(roll[order], force[order], threshold)


def measured_figures(label: str, torque: float, base_radius: float) -> dict:
    roll, force = measured(label)
    static = torque / base_radius
    peak = int(np.argmax(force))
    return {
        "peak_over_static": float(force[peak] / static),
        "peak_roll_deg": float(roll[peak]),
        "zero_force_roll_deg": intervals(roll, force, ZERO_FORCE_SHARE * static),
        "roll_deg": roll.tolist(),
        "force_N": force.tolist(),
    }


def variant(case, section: str, key: str, value: float):
    """The case with one assumed value changed: a [dynamics] value, a factor on a [driveline]
    stiffness, both bodies' bore, or both hubs on radial bearings of the given stiffness (these
    two under their own case name, so that their meshes and ROMs are kept beside the nominal's)."""
    if section == "dynamics":
        return case.with_values({f"dynamics.{key}": value})
    if section == "driveline":
        return case.with_values({f"driveline.{key}": case.data["driveline"][key] * value})
    field, si = (
        (key.removesuffix("_mm"), value * 1e-3) if key.endswith("_mm") else (key.removesuffix("_N_per_m"), value)
    )
    name = {"case.name": f"{case.name}_{field}_{si:g}".replace("+", "")}  # its own meshes and ROM, built once
    if section == "pinion+gear":
        return case.with_values(name | {f"pinion.{key}": value, f"gear.{key}": value})
    return case.with_values(name | {f"lumped.pinion_{key}": value, f"lumped.gear_{key}": value, "rom.hub": "bearing"})


def constant_run(case, rom, rpm: float, torque: float, path: Path) -> tuple[dict, float]:
    """A settled constant-speed run and its tooth-load keys; its wall time (s)."""
    from nlrom.dynamics.run import Manoeuvre, simulate
    from nlrom.post.dte import report
    from nlrom.post.tooth_load import tooth_load_keys

    speed = rpm * math.pi / 30
    ratio = case.gear.teeth / case.pinion.teeth
    duration = RECORDED_GEAR_REVOLUTIONS * ratio * 2 * math.pi / speed * (1 + 1e-9)
    start = time.perf_counter()
    simulate(case, rom, torque, path, Manoeuvre(speed, speed, duration), force=True, progress=False, settled=True)
    wall = time.perf_counter() - start
    return tooth_load_keys(path, report(path).speed_rpm), wall


def sweep(case, rom, torque: float, folder: Path) -> dict:
    """K_v against speed: settled constant-speed runs at SWEEP_RPM (each at most SWEEP_SETTLE_MAX
    gear revolutions of settling), the largest of each run's recorded revolutions. (A speed-up
    would not do: accelerating the rig's 0.24 and 0.85 kg m^2 motor and load through the mesh
    takes hundreds of N m at any ramp short enough to run.)"""
    case = case.with_values({"manoeuvre.settle_gear_revolutions_max": SWEEP_SETTLE_MAX})
    k_v, peaks = [], []
    for rpm in SWEEP_RPM:
        keys, _ = constant_run(case, rom, float(rpm), torque, folder / f"sweep_{torque:g}Nm_{rpm:.0f}rpm.h5")
        k_v.append(keys["dynamic_factor"]["peak_K_v"])
        peaks.append(keys["tooth_load"]["peak_over_static"])
    return sweep_summary(SWEEP_RPM.tolist(), k_v, peaks)


def sweep_summary(speeds, k_v, peaks) -> dict:
    """The sweep's curves: per speed the dynamic factor (mesh force) and the peak tooth load over
    static (one pair: the quantity measured), and where the latter peaks."""
    top = int(np.argmax(peaks))
    return {
        "speeds_rpm": list(speeds),
        "K_v": list(k_v),
        "peak_over_static": list(peaks),
        "peak_tooth_load_over_static": peaks[top],
        "speed_at_peak_rpm": float(speeds[top]),
    }


def table_lines(rows: list[dict]) -> list[str]:
    def zeros(z):
        return "; ".join(f"{a:.1f}-{b:.1f}" for a, b in z) or "-"

    out = [
        "cond  rpm   T [N m] | peak/static meas  pred [band]        | peak roll meas pred [deg] | zero force meas / pred [deg]"
    ]
    for r in rows:
        m, p = r["measured"], r["predicted"]
        band = r.get("band_peak_over_static")
        band_text = f"[{band[0]:.3f}-{band[1]:.3f}]" if band else ""
        out.append(
            f"({r['condition']})  {r['speed_rpm']:4.0f} {r['torque_Nm']:6.2f}  | {m['peak_over_static']:.3f}  "
            f"{p['peak_over_static']:.3f} {band_text:17s} ({100 * (p['peak_over_static'] / m['peak_over_static'] - 1):+.1f} %) "
            f"| {m['peak_roll_deg']:5.1f} {p['peak_roll_deg']:5.1f} | {zeros(m['zero_force_roll_deg'])} / "
            f"{zeros(p['zero_force_roll_deg'])}"
        )
    return out


def plot(rows: list[dict], sweeps: dict, crossings: list, folder: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from nlrom.post.figures import save_figure

    folder.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    for ax, r in zip(axes.flat, rows):
        p, m = r["predicted"], r["measured"]
        static = r["static_N"]
        roll = np.asarray(p["roll_deg"])
        if "band_low" in r:
            ax.fill_between(roll, np.asarray(r["band_low"]) / static, np.asarray(r["band_high"]) / static,
                            color="C0", alpha=0.25, lw=0, label="nlrom, assumed values' range")  # fmt: skip
        ax.plot(roll, np.asarray(p["force_N"]["max"]) / static, "C0", label="nlrom")
        ax.plot(roll, np.asarray(p["static_pair_N"]) / static, "k--", lw=0.8, label="static (LTCA)")
        ax.plot(m["roll_deg"], np.asarray(m["force_N"]) / static, "C3.", ms=2.5, label="measured (TM-103232 Fig. 7)")
        ax.set_title(f"({r['condition']}) {r['speed_rpm']:.0f} rpm, {r['torque_Nm']:g} N m")
        ax.set_ylabel("tooth load / (T / r_b)")
        ax.set_xlim(8, 34)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("driven gear roll angle [deg]")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    paths = [save_figure(fig, folder / "nasa_rig_tooth_load.png")]
    if sweeps:
        fig, ax = plt.subplots(figsize=(10, 5))
        for k, (torque, factor) in enumerate(sweeps.items()):
            ax.plot(
                factor["speeds_rpm"], factor["peak_over_static"], f"C{k}.-", label=f"{torque:g} N m: peak tooth load"
            )
            ax.plot(factor["speeds_rpm"], factor["K_v"], f"C{k}:", lw=0.8, label=f"{torque:g} N m: K_v (mesh force)")
        for r in rows:
            ax.plot(r["speed_rpm"], r["measured"]["peak_over_static"], "kx")
            ax.annotate(f"({r['condition']}) measured", (r["speed_rpm"], r["measured"]["peak_over_static"]), fontsize=8)
        for c in crossings:
            ax.axvline(c["speed_rpm"], color="grey", lw=0.6, ls=":")
            ax.annotate(f"{c['mode_Hz']:.0f} Hz x h{c['harmonic']}", (c["speed_rpm"], 1.0), rotation=90, fontsize=7)
        ax.set_xlabel("pinion speed [rpm]")
        ax.set_ylabel("peak load / static")
        ax.set_title("nlrom, settled runs: peak tooth load and K_v; measured peak tooth loads (x); Campbell crossings")
        ax.legend()
        fig.tight_layout()
        paths.append(save_figure(fig, folder / "nasa_rig_dynamic_factor.png"))
    return paths


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--png", default=None, help="folder for the figures")
    parser.add_argument("--json", default=None, help="write the table and curves to this JSON file")
    parser.add_argument("--no-band", action="store_true", help="skip the assumed values' range")
    parser.add_argument("--no-sweep", action="store_true", help="skip the speed-up sweeps")
    parser.add_argument("--out", default=str(ROOT / "results" / "nasa_rig_28" / "validation"), help="result folder")
    args = parser.parse_args(argv)

    from nlrom.case import load_case
    from nlrom.dynamics.campbell import campbell_diagram
    from nlrom.dynamics.run import run_operators
    from nlrom.reduction.rom import reduced_model

    case = load_case(CASE)
    start = time.perf_counter()
    rom, cached = reduced_model(case, mesh_dir=ROOT / "meshes")
    print(
        f"ROM: {len(rom.positions)} positions, {rom.coupled_dofs} DoFs ({'cached' if cached else f'built in {time.perf_counter() - start:.0f} s'})"
    )
    out = Path(args.out)
    rows = []
    for label, rpm, torque in CONDITIONS:
        keys, wall = constant_run(case, rom, rpm, torque, out / f"condition_{label}.h5")
        load, settle = keys["tooth_load"], keys["settle"]
        row = {
            "condition": label,
            "speed_rpm": rpm,
            "torque_Nm": torque,
            "static_N": load["static_N"],
            "measured": measured_figures(label, torque, rom.base_radius_gear),
            "predicted": load,
            "settle_gear_revolutions": settle["settle_gear_revolutions"],
            "settled": settle["settled"],
            "wall_s": wall,
        }
        print(f"({label}) {rpm:.0f} rpm {torque:g} N m: settled in {settle['settle_gear_revolutions']} gear revolutions "
              f"({settle['settle_s']:.3f} s, {'settled' if settle['settled'] else 'NOT settled'}), wall {wall:.1f} s")  # fmt: skip
        if not args.no_band:
            peaks, curves = [load["peak_over_static"]], [np.asarray(load["force_N"]["max"])]
            row["band_runs"] = {}
            for name, section, key, value in BAND:
                other_case = variant(case, section, key, value)
                changed = section in ("pinion+gear", "bearing")  # another FE model or hub: another ROM
                other_rom = reduced_model(other_case, mesh_dir=ROOT / "meshes")[0] if changed else rom
                other, w = constant_run(other_case, other_rom, rpm, torque, out / f"condition_{label}_band.h5")
                row["band_runs"][name] = {
                    k: other["tooth_load"][k] for k in ("peak_over_static", "peak_roll_deg", "zero_force_roll_deg")
                }
                peaks.append(other["tooth_load"]["peak_over_static"])
                curves.append(
                    np.interp(load["roll_deg"], other["tooth_load"]["roll_deg"], other["tooth_load"]["force_N"]["max"])
                )
                print(f"    {name}: peak/static {peaks[-1]:.3f} (wall {w:.1f} s)")
            row["band_peak_over_static"] = [min(peaks), max(peaks)]
            row["band_low"] = np.min(curves, axis=0).tolist()
            row["band_high"] = np.max(curves, axis=0).tolist()
        rows.append(row)
    sweeps, crossings = {}, []
    if not args.no_sweep:
        for torque in sorted({t for _, _, t in CONDITIONS}):
            start = time.perf_counter()
            sweeps[torque] = sweep(case, rom, torque, out)
            print(
                f"sweep {torque:g} N m: peak tooth load {sweeps[torque]['peak_tooth_load_over_static']:.3f} x static at "
                f"{sweeps[torque]['speed_at_peak_rpm']:.0f} rpm, largest K_v {max(sweeps[torque]['K_v']):.3f} "
                f"(wall {time.perf_counter() - start:.1f} s)"
            )
        diagram = campbell_diagram(
            run_operators(case, rom, CONDITIONS[0][2]), (SWEEP_RPM[0], SWEEP_RPM[-1]), case.pinion.teeth, 3
        )
        crossings = [
            {"speed_rpm": c["speed_rpm"], "harmonic": c["harmonic"], "mode_Hz": c["frequency_Hz"]}
            for c in diagram.crossings()
            if c["participation"] >= CROSSING_PARTICIPATION
        ]
    print("\n".join(table_lines(rows)))
    if args.png:
        for path in plot(rows, sweeps, crossings, Path(args.png)):
            print(path)
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {"conditions": rows, "sweeps": {f"{t:g}": s for t, s in sweeps.items()}, "crossings": crossings},
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
