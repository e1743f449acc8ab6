"""Benchmark: Craig-Bampton NL-ROM build of hcr_spur (2D) at 32 and 64 mesh positions.

Each configuration runs in its own process so that its peak memory (ru_maxrss) is its own.
The meshes are generated once beforehand into a temporary folder (the build then loads them
from the cache, as a second ``nlrom reduce`` does), so the build time is the reduction alone:
two body assemblies per body, the full FE and hub-fixed modal analyses, one Craig-Bampton basis,
accuracy check and transfer per position and body, and the drive/coast LTCA tables.
Prints the DoFs, build time, peak memory, the accuracy figures (first 10 flexible modes of each
body against the full FE model, worst over positions) and the coupled mode nearest the 3000 rpm
mesh frequency, and the 64/32 time ratio (the reference run is the 32-position one). The CPU
time and the load average beside the wall time tell a run on a busy machine.

Run:  python tools/bench_reduce.py [--positions 32 64]
Aims (issue 5): under 5 minutes and under 8 GiB per configuration.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "hcr_spur.toml"


def one(positions: int, mesh_dir: str) -> dict:
    import numpy as np

    from nlrom.case import load_case
    from nlrom.reduction.rom import build_rom

    case = load_case(CASE)
    start, cpu = time.perf_counter(), time.process_time()
    rom = build_rom(case, positions, mesh_dir)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    mesh_frequency_3000 = 3000 / 60 * case.pinion.teeth
    modes = np.asarray(rom.coupled_modes_Hz)
    near = float(modes[np.argmin(np.abs(modes - mesh_frequency_3000))])
    return {
        "positions": positions,
        "build_s": wall,
        "cpu_s": cpu,
        "load_average": os.getloadavg()[0],
        "peak_memory_GiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
        "dofs": rom.summary()["dofs"],
        "accuracy": rom.accuracy(),
        "interior_modes": rom.summary()["interior_modes"],
        "coupled_modes_Hz": [float(f) for f in modes[:6]],
        "mesh_frequency_3000rpm_Hz": mesh_frequency_3000,
        "coupled_mode_near_3000rpm_Hz": near,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--positions", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--one", type=int)
    ap.add_argument("--mesh-dir")
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.mesh_dir)))
        return
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    with tempfile.TemporaryDirectory() as mesh_dir:
        from nlrom.case import load_case
        from nlrom.mesh import body_meshes

        start = time.perf_counter()
        body_meshes(load_case(CASE), 2, mesh_dir)
        print(f"hcr_spur 2D meshes generated in {time.perf_counter() - start:.1f} s (not in the build times)")
        reference = None
        for positions in args.positions:
            proc = subprocess.run(
                [sys.executable, __file__, "--one", str(positions), "--mesh-dir", mesh_dir],
                capture_output=True,
                text=True,
                check=True,
            )
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            reference = reference or r["build_s"]
            d, acc = r["dofs"], r["accuracy"]
            ratio = r["build_s"] / reference
            print(
                f"hcr_spur 2D, {positions:3d} positions: build {r['build_s']:7.1f} s ({ratio:.2f} x "
                f"the first configuration; CPU {r['cpu_s']:.1f} s, load average {r['load_average']:.1f} on "
                f"{os.cpu_count()} cores), peak memory {r['peak_memory_GiB']:5.2f} GiB, DoFs pinion {d['pinion']}, "
                f"gear {d['gear']}, coupled {d['coupled']} (interior modes {r['interior_modes']})"
            )
            for body in ("pinion", "gear"):
                print(
                    f"    {body:6s}: first 10 flexible modes vs full FE, worst over positions: frequency error "
                    f"{acc[body]['max_freq_error_pct']:.2e} %, MAC {acc[body]['min_mac']:.6f}"
                )
            print(
                f"    coupled modes [Hz] at position 0: {', '.join(f'{f:.1f}' for f in r['coupled_modes_Hz'])}; "
                f"nearest the 3000 rpm mesh frequency {r['mesh_frequency_3000rpm_Hz']:.0f} Hz: "
                f"{r['coupled_mode_near_3000rpm_Hz']:.1f} Hz"
            )
    print(
        "aims: build < 5 min, peak memory < 8 GiB per configuration; <= 500 coupled DoFs, error <= 0.1 %, MAC >= 0.95"
    )


if __name__ == "__main__":
    main()
