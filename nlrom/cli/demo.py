"""``nlrom demo``: the main job (:func:`nlrom.pipeline.chain`) on the embedded demo case, each
stage printed as it is done."""

from __future__ import annotations

import time
from pathlib import Path

from nlrom.case import load_case
from nlrom.errors import check_writable
from nlrom.cli.bodies import geometry_lines, mesh_lines, mesh_summary, modes_lines
from nlrom.cli.common import MESH_DIR, progress_printer
from nlrom.cli.rom import report_lines


def register(verbs) -> None:
    p = verbs.add_parser("demo", parents=[MESH_DIR], help="run the main job on the embedded demo case")
    p.add_argument("--output", default="results/demo", metavar="DIR", help="folder for the demo's pictures and results")
    p.set_defaults(run=cmd_demo)


def cmd_demo(args) -> int:
    """The whole chain on the demo case: geometry, meshes, modes of both bodies, loaded tooth
    contact (STE, mesh stiffness), the Craig-Bampton NL-ROM and the speed-up run with its DTE
    report (spectrogram and mean DTE vs speed), with pictures."""
    from importlib.resources import files

    from nlrom.pipeline import chain

    case = load_case(str(files("nlrom") / "data" / "demo.toml"))  # package data: works from any folder
    output = Path(args.output)
    check_writable(output, "--output", folder=True)  # before any work (--mesh-dir: nlrom.cli.check_output_folders)
    start = time.perf_counter()
    for stage, result in chain(case, output, args.mesh_dir, mode_progress=progress_printer(False)):
        print("\n".join(_stage_lines(stage, result)), flush=True)
    print(
        f"demo done in {time.perf_counter() - start:.1f} s; pictures in {output}/modes, {output}/stiffness "
        f"and {output}/dynamics"
    )
    return 0


def _stage_lines(stage: str, result) -> list[str]:
    if stage == "geometry":
        return geometry_lines(result)
    if stage == "meshes":
        return mesh_lines(mesh_summary(result))
    if stage == "modes":
        summary = result.modes.summary() | {"png": [str(p) for p in result.pictures]}
        return modes_lines(result.body, result.hub, result.dim, summary)
    if stage == "stiffness":
        study, pictures = result
        lines = []
        for entry in study.summary():
            d = entry["drive"]
            lines.append(
                f"stiffness {entry['torque_Nm']:g} N m: mean {d['mean_N_per_m']:.4e} N/m, p2p "
                f"{d['peak_to_peak_N_per_m']:.3e} N/m, STE {d['ste_mean_um']:.3f} um "
                f"(ISO 6336 {entry['iso6336_mesh_stiffness_N_per_m']:.4e} N/m)"
            )
        return lines + [f"  {p}" for p in pictures]
    if stage == "rom":
        rom, cached = result
        accuracy = rom.accuracy()
        return [
            f"ROM: {len(rom.positions)} positions, {rom.coupled_dofs} coupled DoFs{' (cached)' if cached else ''},"
            f" max frequency error {max(a['max_freq_error_pct'] for a in accuracy.values()):.1e} %, min MAC "
            f"{min(a['min_mac'] for a in accuracy.values()):.6f}, lowest coupled mode "
            f"{rom.coupled_modes_Hz[0]:.0f} Hz"
        ]
    summary = result.report.summary() | {"png": [str(p) for p in result.pictures]}
    return report_lines(result.result, summary)
