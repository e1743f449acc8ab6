"""Mesh-stiffness validation table of docs/contact.md: FE LTCA (2D, each plane model) beside
ISO 6336-1, the PEM with Sainsot's fillet foundation, and the pitch-point compliance breakdown.

    python tools/mesh_stiffness_table.py [CASE.toml ...] [--3d] [--mesh-dir DIR]

Default cases: cases/validation/spur_*.toml. ``--3d`` adds the single-pair stiffness of the 3D
tet10 bodies (cases/validation/small_3d_17_23.toml unless cases are given; large pairs need
tens of GiB). Prints one block per case; figures are SI unless the name says otherwise.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from nlrom.case import load_case  # noqa: E402
from nlrom.contact.ltca import contact_setup  # noqa: E402
from nlrom.contact.study import mesh_stiffness_study  # noqa: E402
from nlrom.stiffness.pem import pem_mesh_stiffness  # noqa: E402
from nlrom.mesh import body_meshes  # noqa: E402


def two_d(case, mesh_dir, plane_model):
    variant = case.with_values({"mesh.plane_model": plane_model})
    meshes = {k: r.body for k, r in body_meshes(variant, 2, mesh_dir).items()}
    return mesh_stiffness_study(variant, positions=32, setup=contact_setup(variant, meshes))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", type=Path)
    parser.add_argument("--3d", dest="three_d", action="store_true")
    parser.add_argument("--mesh-dir", type=Path, default=ROOT / "meshes")
    args = parser.parse_args()
    cases = args.cases or (
        [ROOT / "cases/validation/small_3d_17_23.toml"]
        if args.three_d
        else sorted((ROOT / "cases/validation").glob("spur_*.toml"))
    )
    print(f"machine: {platform.machine()}, {platform.python_version()}")
    for path in cases:
        case = load_case(path)
        start = time.perf_counter()
        studies = {m: two_d(case, args.mesh_dir, m) for m in ("generalised", "stress", "strain")}
        study = studies["generalised"]
        entry = study.summary()[0]
        pem = pem_mesh_stiffness(case, positions=128).transverse.mean()
        iso = study.iso6336_mesh_stiffness
        between = study.drive.secant_stiffness[0].mean()
        without = study.without_bodies("drive")[0].mean()
        print(
            f"\n{case.name}: {case.description} (torque {entry['torque_Nm']:g} N m, "
            f"psi {entry['plane_model']['strain_fraction']})"
        )
        print(
            f"  mean mesh stiffness (N/m): FE between bores {between:.4g}, FE without bodies {without:.4g}, "
            f"ISO 6336-1 {iso:.4g}, PEM {pem:.4g}"
        )
        print(
            f"  ratios: between/ISO {between / iso:.3f}, between/PEM {between / pem:.3f}, "
            f"without/ISO {without / iso:.3f}, without/PEM {without / pem:.3f}"
        )
        for model, s in studies.items():
            print(
                f"  2D {model:11s}: mean between bores {s.drive.secant_stiffness[0].mean():.4g}, single pair "
                f"{s.single_pair['drive', 0][0]:.4g}"
            )
        b = entry["compliance_breakdown"]["drive"]
        ref = b["references_m_per_N"]
        print(
            "  pitch-point pair (m/N): "
            + ", ".join(f"{k} {b[k + '_m_per_N']:.4g}" for k in ("tooth", "foundation", "body", "contact", "total"))
        )
        print("  references (m/N): " + ", ".join(f"{k} {v:.4g}" for k, v in ref.items()))
        print(
            f"  single-pair stiffness {entry['single_pair_stiffness_N_per_m']['drive']:.4g} N/m between "
            f"{entry['single_pair_loads_N'][0]:.0f} and {entry['single_pair_loads_N'][1]:.0f} N"
        )
        if args.three_d:
            case3 = case.with_values({"mesh.dim": 3})
            three = mesh_stiffness_study(case3, [entry["torque_Nm"]], positions=8, mesh_dir=args.mesh_dir)
            k3 = three.single_pair["drive", 0][0]
            print(
                f"  3D tet10: mean between bores {three.drive.secant_stiffness[0].mean():.4g} N/m, single pair "
                f"{k3:.4g} N/m ({three.full_fe_dofs} DoFs); 2D / 3D single pair: "
                + ", ".join(f"{m} {s.single_pair['drive', 0][0] / k3:.4f}" for m, s in studies.items())
            )
            face = three.summary()[0]["drive"]
            print(
                f"  3D face load factor {face['face_load_factor']:.3f}, loaded share of the face at least "
                f"{face['loaded_face_share_min']:.2f}"
            )
        print(f"  ({time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
