"""Benchmark: the 3D LTCA of hcr_spur at the seed's size (cases/hcr_spur_3d.toml, about 0.56
million FE DoFs for both bodies), beside 2D at the same element sizes and at the 2D default.

Prints the work estimate, the time of each step (meshes, assembly + factorisation + flank
compliance solves of both bodies, the LTCA at --positions positions x 3 torques x 2 flanks), the
peak resident memory of the process, and per torque the mean and peak-to-peak mesh stiffness, the
STE and the 3D face load factor. The 3D part runs in this process; the peak memory is its own.
Run:  python tools/bench_ltca3d.py [--positions 32] [--no-2d] [--gear-web-offset-mm 4]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import time
from pathlib import Path

import numpy as np

from nlrom.case import load_case
from nlrom.contact.ltca import contact_setup
from nlrom.contact.study import mesh_stiffness_study
from nlrom.mesh import body_meshes

ROOT = Path(__file__).resolve().parents[1]


def peak_GiB() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def report(label: str, study) -> None:
    for entry in study.summary():
        d = entry["drive"]
        face = ""
        if "face_load_factor" in d:
            q = np.nansum(np.array(d["face_load_N_per_mm"], dtype=float), axis=1).mean(axis=0)
            z = np.array(d["face_strips_mm"])
            face = (
                f", face load factor {d['face_load_factor']:.3f}, load centroid z {(q * z).sum() / q.sum():+.2f} mm"
                f", load per width at -b/2 .. +b/2 {q[0]:.0f} .. {q[-1]:.0f} N/mm"
            )
        print(
            f"  {label:26s} {entry['torque_Nm']:6.1f} N m drive: k mean {d['mean_N_per_m']:.4e} N/m, p2p "
            f"{d['peak_to_peak_N_per_m']:.3e}; STE mean {d['ste_mean_um']:.3f} um, p2p {d['ste_peak_to_peak_um']:.3f} um"
            + face
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--positions", type=int, default=32)
    ap.add_argument("--mesh-dir", default="meshes")
    ap.add_argument("--no-2d", action="store_true", help="the 3D run only")
    ap.add_argument("--gear-web-offset-mm", type=float, default=0.0, help="the gear web off mid-face (3D only)")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    case = load_case(ROOT / "cases" / "hcr_spur_3d.toml")
    if args.gear_web_offset_mm:
        case = case.with_values({"gear.web_offset_mm": args.gear_web_offset_mm})
        args.no_2d = True  # a 2D body has no axial offset
        print(f"gear web offset {args.gear_web_offset_mm:g} mm")
    start = time.perf_counter()
    meshes = {k: r.body for k, r in body_meshes(case, 3, args.mesh_dir).items()}
    mesh_s = time.perf_counter() - start
    dofs = {k: 3 * len(m.nodes) for k, m in meshes.items()}
    print(f"hcr_spur_3d: {dofs} FE DoFs ({sum(dofs.values()):,}); meshes {mesh_s:.1f} s")
    start = time.perf_counter()
    setup = contact_setup(case, meshes, progress=lambda m: print(f"  {m}", flush=True))
    setup_s = time.perf_counter() - start
    start = time.perf_counter()
    three = mesh_stiffness_study(case, positions=args.positions, setup=setup)
    solve_s = time.perf_counter() - start
    print(
        f"3D: flank compliance (assembly, factorisation, solves) {setup_s:.1f} s, LTCA {args.positions} positions "
        f"x {len(three.drive.torques)} torques x 2 flanks {solve_s:.1f} s; total with meshes "
        f"{mesh_s + setup_s + solve_s:.1f} s; peak memory {peak_GiB():.2f} GiB"
    )
    report("3D tet10", three)
    if args.no_2d:
        return
    same = case.with_values({"mesh.dim": 2})
    default = load_case(ROOT / "cases" / "hcr_spur.toml")
    for label, variant in (("2D, same element sizes", same), ("2D, hcr_spur.toml default", default)):
        report(label, mesh_stiffness_study(variant, positions=args.positions, mesh_dir=args.mesh_dir))


if __name__ == "__main__":
    main()
