"""Benchmark of the NL-ROM stepper on hcr_spur (2D, 32 positions; ``--case`` another, e.g. hcr_spur_3d).

Prints, in one process on this machine:
- steps per second of the numba stepper (modal, the contacts solved in their columns) at the ROM's size, median of
  repeats over one mesh-cycle-rich block at 3000 rpm;
- the same for the straightforward reference: the dense numpy twin, which assembles the full
  Newmark matrix of the ROM and solves it with LAPACK every step (integrate(..., engine="python")),
  and the ratio of the two;
- the wall time of one full hcr_spur speed-up as the case defines it (1000 to 5000 rpm in 20 s)
  at the first torque, unless --no-sweep (or --sweep-torque T).

- with --baseline REV: the same blocks on the stepper module of git revision REV
  (nlrom/dynamics/stepper.py there, on today's operators), interleaved with today's in
  alternating order, and the ratio of the medians (after / before): a refactoring of the kernel
  is held to it.

Run: python tools/bench_stepper.py [--case cases/hcr_spur.toml] [--mesh-dir meshes] [--positions 32] [--no-sweep]
[--sweep-torque 15] [--baseline REV]
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nlrom.case import load_case  # noqa: E402
from nlrom.dynamics.run import (
    manoeuvre_from_case,
    run_operators,
    run_settings,
    simulate,
    static_state,  # noqa: E402
    step_plan,
)
from nlrom.dynamics import stepper  # noqa: E402
from nlrom.post.dte import report  # noqa: E402
from nlrom.reduction.rom import reduced_model  # noqa: E402


def _block(ops, plan, steps, engine="numba", module=stepper) -> float:
    u, active = static_state(ops, 0)
    state = module.StepperState.at_rest(u, active)
    dt = np.full(steps, plan.angle_step(0) / (3000 * math.pi / 30))
    start = time.perf_counter()
    module.integrate(ops, state, dt, substeps=plan.substeps[0], engine=engine)
    return steps / (time.perf_counter() - start)


def _stepper_at(revision: str, folder: Path):
    """The module nlrom/dynamics/stepper.py of git ``revision``, imported from ``folder``."""
    source = subprocess.run(
        ["git", "show", f"{revision}:nlrom/dynamics/stepper.py"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    path = folder / "stepper_baseline.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("stepper_baseline", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _compare(ops, plan, block, revision: str) -> None:
    """Steps per second of today's stepper and of ``revision``'s, interleaved in alternating order,
    6 blocks each."""
    with tempfile.TemporaryDirectory() as tmp:
        before = _stepper_at(revision, Path(tmp))
        _block(ops, plan, plan.substeps[0], module=before)  # compile
        rates = {"after": [], "before": []}
        for r in range(6):  # the order alternates: the block run second was up to 7 % slower (an A/A check)
            order = (("before", before), ("after", stepper))[:: 1 if r % 2 == 0 else -1]
            for name, module in order:
                rates[name].append(_block(ops, plan, block, module=module))
    after, old = statistics.median(rates["after"]), statistics.median(rates["before"])
    print(
        f"stepper of {revision}: {old:,.0f} steps/s; today's: {after:,.0f} steps/s (medians of 6 x {block} steps, interleaved in alternating order)"
    )
    print(f"ratio after / before: {after / old:.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--positions", type=int, default=None)
    parser.add_argument("--no-sweep", action="store_true")
    parser.add_argument("--sweep-torque", type=float, default=None)
    parser.add_argument("--baseline", default=None, help="git revision whose stepper to compare with")
    parser.add_argument("--case", default=str(ROOT / "cases" / "hcr_spur.toml"))
    parser.add_argument("--mesh-dir", default=str(ROOT / "meshes"))
    args = parser.parse_args()
    case = load_case(args.case)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, python "
        f"{platform.python_version()}, numpy {np.__version__}"
    )
    start = time.perf_counter()
    rom, cached = reduced_model(case, args.positions, args.mesh_dir)
    print(
        f"{case.name} ROM: {len(rom.positions)} positions, {rom.coupled_dofs} coupled DoFs "
        f"({'cached' if cached else f'built in {time.perf_counter() - start:.1f} s'})"
    )
    torque = args.sweep_torque or case.manoeuvre.torques[0]
    settings = run_settings(case)
    ops = run_operators(case, rom, torque)
    manoeuvre = manoeuvre_from_case(case)
    plan = step_plan(case, ops.positions, manoeuvre, settings["resolved_frequency"])
    print(
        f"stepper: {ops.eigenvalues.shape[1]} modal DoFs per position ({int(ops.dynamic_modes[0].sum())} with "
        f"inertia below {settings['resolved_frequency']:.0f} Hz), {plan.substeps[0]} to {plan.substeps[-1]} steps per "
        "position over the sweep (the first revolution's for the blocks below)"
    )
    block = 4 * plan.steps_per_mesh_cycle(0)
    _block(ops, plan, plan.substeps[0])  # compile
    fast = [_block(ops, plan, block) for _ in range(5)]
    dense = [_block(ops, plan, plan.steps_per_mesh_cycle(0) // 4, engine="python") for _ in range(3)]
    f_med, d_med = statistics.median(fast), statistics.median(dense)
    print(f"numba stepper: {f_med:,.0f} steps/s (median of 5 x {block} steps)")
    print(f"dense numpy reference (full Newmark matrix solved every step): {d_med:,.0f} steps/s (median of 3)")
    print(f"ratio numba / dense: {f_med / d_med:.0f}x")
    if args.baseline:
        _compare(ops, plan, block, args.baseline)
    if args.no_sweep:
        return
    total_steps = plan.total
    print(
        f"full sweep: {manoeuvre.speed_start * 30 / math.pi:.0f} to {manoeuvre.speed_end * 30 / math.pi:.0f} rpm "
        f"in {manoeuvre.duration:g} s at {torque:g} N m: {total_steps:,} steps"
    )
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        path = simulate(case, rom, torque, Path(tmp) / "sweep.h5", progress=False)
        wall = time.perf_counter() - start
        summary = report(path).summary()
    print(
        f"full sweep wall time: {wall:.1f} s ({total_steps / wall:,.0f} steps/s including transfers and file "
        f"writing); [Bruzzone-NLROM]'s NL-ROM: about 4 h"
    )
    print(
        f"  peak mean DTE {summary['peak_mean_dte_um']:.2f} um at {summary['speed_at_peak_rpm']:.0f} rpm, "
        f"contact loss steps {summary['contact_loss_steps']}, impacts {summary['impacts']}"
    )


if __name__ == "__main__":
    main()
