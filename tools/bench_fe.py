"""Benchmark: FE assembly and 20 modes of the hcr_spur bodies (2D default mesh) and of a 3D
mesh of the gear with at least 150k DoFs.

Each configuration runs in its own process so its peak memory (ru_maxrss) is its own.
Prints DoFs, assembly time (median of --repeats), time for 20 modes (shift-invert eigsh, one
run), and peak resident memory. Run:  python tools/bench_fe.py [--repeats 3] [--skip-3d]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: 3D gear mesh for the benchmark: coarser than the 2D default so it fits 2 cores / 24 GiB
MESH_3D = {"mesh.flank_element_size_mm": 2.0, "mesh.body_element_size_mm": 6.0, "mesh.axial_element_size_mm": 5.0}


def one(name: str, dim: int, repeats: int) -> dict:
    from nlrom.case import load_case
    from nlrom.fe.body_model import body_model
    from nlrom.fe.modal import modal_analysis
    from nlrom.geometry import pair_geometry
    from nlrom.mesh import build_body_mesh

    case = load_case(ROOT / "cases" / "hcr_spur.toml")
    if dim == 3:
        case = case.with_values(MESH_3D)
    mesh = build_body_mesh(case, pair_geometry(case), name, dim)
    body_model(case, name, mesh=mesh)  # warm-up: numba compile / cache load
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        model = body_model(case, name, mesh=mesh)
        times.append(time.perf_counter() - start)
    start = time.perf_counter()
    modes = modal_analysis(model.central.stiffness, model.central.mass, 20)
    modes_s = time.perf_counter() - start
    return {
        "body": name,
        "dim": dim,
        "dofs": int(model.central.stiffness.shape[0]),
        "assembly_s": statistics.median(times),
        "modes_20_s": modes_s,
        "first_flexible_Hz": float(modes.frequencies_hz[1]),
        "peak_memory_GiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-3d", action="store_true")
    ap.add_argument("--one", nargs=2, metavar=("BODY", "DIM"))
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one[0], int(args.one[1]), args.repeats)))
        return
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    configs = [("pinion", 2), ("gear", 2)] + ([] if args.skip_3d else [("gear", 3)])
    for name, dim in configs:
        proc = subprocess.run(
            [sys.executable, __file__, "--one", name, str(dim), "--repeats", str(args.repeats)],
            capture_output=True,
            text=True,
            check=True,
        )
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        print(
            f"hcr_spur {r['body']:6s} {r['dim']}D: {r['dofs']:8d} DoFs  assembly {r['assembly_s']:6.2f} s "
            f"(median of {args.repeats})  20 modes {r['modes_20_s']:7.2f} s  peak memory "
            f"{r['peak_memory_GiB']:5.2f} GiB  first flexible mode {r['first_flexible_Hz']:.1f} Hz"
        )
    print("aims: 2D assembly < 10 s, 20 modes < 60 s, 3D within 16 GiB")


if __name__ == "__main__":
    main()
