"""Where contact loss starts on a resonance of the NL-ROM: the mesh damping ratio (and the torque)
below which a loaded tooth pair opens in the steady state at a mesh-harmonic crossing
(docs/validation.md, "[Bruzzone-NLROM]").

    python tools/contact_loss_threshold.py [CASE] [--torque 15] [--harmonic 3] [--damping 0.03 0.0005]
                                           [--torques 15 50 100] [--cycles 400] [--body-damping 0.01]

The speed-up of a run passes each crossing of mesh harmonic h with the mesh mode in about one
resonance bandwidth per 0.1 s (hcr_spur: 200 rpm/s against zeta_m 4574 rpm), so the steady
state at the crossing bounds what the speed-up reaches there. For each damping ratio (bisection
between the two given, in log) the case runs at constant speed on the crossing of the Campbell
diagram, whose speed is then refined by the peak of a scan over +-5 %, for ``--cycles`` mesh cycles
from the static state, and the second half's contact-loss steps and impacts are counted.
Prints the highest damping with contact loss, the lowest without, their DTE, and the same
check at the given damping over ``--torques``.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nlrom.case import load_case, study_torques  # noqa: E402
from nlrom.dynamics.campbell import campbell_diagram  # noqa: E402
from nlrom.dynamics.run import manoeuvre_from_case, run_operators, speed_range_rpm, static_state  # noqa: E402
from nlrom.dynamics.stepper import StepperState, integrate  # noqa: E402
from nlrom.reduction.rom import reduced_model  # noqa: E402


def steady_state(case, rom, torque: float, damping: float, rpm: float, cycles: int, substeps: int) -> dict:
    """Constant speed ``rpm`` from the static state, mesh damping ratio ``damping``: the second
    half's DTE, loss steps and impacts."""
    case = case.with_values({"dynamics.mesh_damping_ratio": damping})
    ops = run_operators(case, rom, torque)
    u, active = static_state(ops, 0)
    state = StepperState.at_rest(u, active)
    steps = cycles * ops.positions * substeps
    dt = np.full(steps, 2 * math.pi / (case.pinion.teeth * ops.positions * substeps) / (rpm * math.pi / 30))
    half = steps // 2
    integrate(ops, state, dt[:half], substeps=substeps)  # settle: the state advances in place
    out, loss = integrate(ops, state, dt[half:], first=half, substeps=substeps)
    dte = out["dte"]
    return {
        "damping": damping,
        "torque_Nm": torque,
        "rpm": rpm,
        "loss_steps": int(loss),
        "impacts": int(out["impacts"].sum()),
        "p2p_dte_um": float(np.ptp(dte) * 1e6),
        "mean_dte_um": float(np.mean(np.abs(dte - ops.ste.mean())) * 1e6),
        "ste_mean_um": float(ops.ste.mean() * 1e6),
    }


def crossing_speed(case, rom, torque: float, harmonic: int) -> float:
    """Speed (rpm) where mesh harmonic ``harmonic`` meets the Campbell mode with the largest
    share of the static DTE (the mesh mode)."""
    ops = run_operators(case, rom, torque)
    lo, hi = speed_range_rpm(manoeuvre_from_case(case))
    diagram = campbell_diagram(ops, (0.0, 1e6), case.pinion.teeth, harmonic, max_frequency_Hz=2e5)
    mesh_mode = int(np.argmax(diagram.participation)) + 1
    speed = float(diagram.frequencies_Hz[:, mesh_mode - 1].mean() * 60 / (harmonic * case.pinion.teeth))
    if not lo <= speed <= hi:
        print(
            f"  (harmonic {harmonic} meets the mesh mode at {speed:.0f} rpm, outside the case's {lo:.0f} to "
            f"{hi:.0f} rpm)"
        )
    return speed


def substeps_at(case, rom, rpm: float) -> int:
    """Steps per position for 10 steps per period of 60 kHz (the torque drive's resolved band)."""
    return max(1, math.ceil(10 * 60000.0 / (case.pinion.teeth * rpm / 60) / len(rom.positions)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", nargs="?", default=str(ROOT / "cases" / "hcr_spur.toml"))
    parser.add_argument("--torque", type=float, default=15.0)
    parser.add_argument("--harmonic", type=int, default=3)
    parser.add_argument("--damping", type=float, nargs=2, default=(0.03, 0.0005), metavar=("HIGH", "LOW"))
    parser.add_argument("--torques", type=float, nargs="*", default=(15.0, 50.0, 100.0))
    parser.add_argument("--cycles", type=int, default=400)
    parser.add_argument("--substeps", type=int, default=0, help="steps per position (0: 10 per period at 60 kHz)")
    parser.add_argument("--bisections", type=int, default=5)
    parser.add_argument(
        "--body-damping",
        type=float,
        default=None,
        help="[dynamics] body_damping_ratio for every run (default: the case's)",
    )
    args = parser.parse_args()
    case = load_case(args.case)
    if args.body_damping is not None:
        case = case.with_values({"dynamics.body_damping_ratio": args.body_damping})
    rom_table = study_torques(case, purpose="table")
    table = tuple(sorted(set(rom_table) | set(args.torques) | {args.torque}))
    if table != tuple(sorted(rom_table)):  # a ROM with these torques in its stiffness table
        case = case.with_values({"contact.torques_Nm": list(table)})
    start = time.perf_counter()
    rom, _ = reduced_model(case)
    print(
        f"{case.name}: {platform.machine()}, ROM {rom.coupled_dofs} DoFs at {len(rom.positions)} positions, "
        f"stiffness table {table} N m, body damping {case.dynamics.body_damping_ratio:g} at "
        f"{case.dynamics.body_damping_frequency:g} Hz"
    )
    crossing = crossing_speed(case, rom, args.torque, args.harmonic)
    substeps = args.substeps or substeps_at(case, rom, crossing)
    scan = [
        steady_state(case, rom, args.torque, args.damping[0], crossing * f, args.cycles, substeps)
        for f in np.linspace(0.95, 1.05, 11)
    ]  # the mesh mode spans -1 to +3 % of its mean over the cycle
    rpm = max(scan, key=lambda r: r["p2p_dte_um"])["rpm"]
    print(
        f"harmonic {args.harmonic} meets the mesh mode at {crossing:.0f} rpm (Campbell); steady-state peak at "
        f"{rpm:.0f} rpm (scan at zeta_m {args.damping[0]:g}: "
        + ", ".join(f"{r['rpm']:.0f} rpm {r['p2p_dte_um']:.3f} um" for r in scan)
        + ")"
    )
    high, low = (steady_state(case, rom, args.torque, z, rpm, args.cycles, substeps) for z in args.damping)
    for r in (high, low):
        print(
            f"  zeta_m {r['damping']:.5f}: loss steps {r['loss_steps']}, impacts {r['impacts']}, "
            f"p2p DTE {r['p2p_dte_um']:.3f} um, STE mean {r['ste_mean_um']:.3f} um"
        )
    if high["loss_steps"] or not low["loss_steps"]:
        print("  no bracket: contact loss at both or neither damping ratio")
    else:
        for _ in range(args.bisections):
            mid = math.sqrt(high["damping"] * low["damping"])
            r = steady_state(case, rom, args.torque, mid, rpm, args.cycles, substeps)
            print(
                f"  zeta_m {mid:.5f}: loss steps {r['loss_steps']}, impacts {r['impacts']}, "
                f"p2p DTE {r['p2p_dte_um']:.3f} um"
            )
            high, low = (high, r) if r["loss_steps"] else (r, low)
        print(
            f"contact loss starts between zeta_m {low['damping']:.5f} (loss) and {high['damping']:.5f} (none) "
            f"at {args.torque:g} N m, {rpm:.0f} rpm"
        )
        for torque in args.torques:  # at each torque's own crossing, moved as the scan moved it
            speed = rpm * crossing_speed(case, rom, torque, args.harmonic) / crossing
            for z in (low["damping"], high["damping"]):
                r = steady_state(case, rom, torque, z, speed, args.cycles, substeps)
                print(
                    f"  {torque:g} N m, zeta_m {z:.5f}: loss steps {r['loss_steps']}, impacts {r['impacts']}, "
                    f"p2p DTE / STE mean {r['p2p_dte_um'] / r['ste_mean_um']:.3f}"
                )
    print(f"wall {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
