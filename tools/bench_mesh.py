"""Benchmark: mesh both hcr_spur bodies in 2D (and 3D) at the default size.

Prints, per body, the median wall time over repeats of the whole build (gmsh sector +
replication, no cache), node and element counts, and the machine. Run:
    python tools/bench_mesh.py [--repeats 3] [--dim 2]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

from nlrom.case import load_case
from nlrom.geometry import pair_geometry
from nlrom.mesh import build_body_mesh

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dim", type=int, nargs="+", default=[2, 3])
    args = ap.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}"
    )
    case = load_case(ROOT / "cases" / "hcr_spur.toml")
    pair = pair_geometry(case)
    for dim in args.dim:
        total = 0.0
        for name in ("pinion", "gear"):
            times = []
            for _ in range(args.repeats):
                start = time.perf_counter()
                body = build_body_mesh(case, pair, name, dim)
                times.append(time.perf_counter() - start)
            median = statistics.median(times)
            total += median
            print(
                f"hcr_spur {name:6s} {dim}D: {median:7.3f} s median of {args.repeats}, "
                f"{len(body.nodes):8d} nodes, {len(body.elements):8d} {body.element_type}, "
                f"{body.nodes.size} DoFs"
            )
        print(f"hcr_spur both bodies {dim}D: {total:.3f} s (aim for 2D: under 30 s)")


if __name__ == "__main__":
    main()
