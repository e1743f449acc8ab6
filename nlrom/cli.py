"""``nlrom <verb>``: a thin layer that parses, calls the library, prints and writes files.

Bad input (case files, options, impossible geometry, failed meshes) prints one line on stderr
and exits with code 2, with no traceback and no partial output file.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from nlrom.case import NlromInputError, load_case, study_torques

EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


def _print_json(data) -> None:
    print(json.dumps(data, indent=2, default=float))


def cmd_geometry(args) -> int:
    from nlrom.geometry import geometry_summary, pair_geometry

    summary = geometry_summary(pair_geometry(load_case(args.case)))
    if args.json:
        _print_json(summary)
        return 0
    for body in ("pinion", "gear"):
        g = summary[body]
        print(f"{body:7s} z = {g['teeth']:4d}  r_b = {g['base_radius_mm']:9.4f} mm  r = {g['pitch_radius_mm']:9.4f} mm"
              f"  r_a = {g['tip_radius_mm']:9.4f} mm  r_f = {g['root_radius_mm']:9.4f} mm"
              f"  s_a = {g['tip_thickness_mm']:.3f} mm")
    p = summary["pair"]
    print(f"pair    a = {p['centre_distance_mm']:.4f} mm  alpha_w = {p['working_pressure_angle_deg']:.4f} deg"
          f"  eps_alpha = {p['transverse_contact_ratio']:.4f}  eps_beta = {p['overlap_ratio']:.4f}"
          f"  j_bt = {p['backlash_line_of_action_um']:.2f} um")
    return 0


def cmd_mesh(args) -> int:
    from nlrom.mesh import body_meshes

    case = load_case(args.case)
    formats = ["msh", "vtu", *[f for f in args.format if f not in ("msh", "vtu")]]
    reports = body_meshes(case, args.dim, args.mesh_dir, formats, verbose=args.verbose)
    out = {}
    for name, report in reports.items():
        body = report.body
        out[name] = {"nodes": len(body.nodes), "elements": len(body.elements), "element_type": body.element_type,
                     "dim": body.dim, "dofs": body.nodes.size, "teeth": body.teeth,
                     "nodes_per_sector": body.nodes_per_sector, "min_quality": report.min_quality,
                     "files": [str(f) for f in report.files], "cached": report.cached,
                     "time_s": report.seconds}
    if args.json:
        _print_json(out)
        return 0
    for name, o in out.items():
        print(f"{name:7s} {o['nodes']:8d} nodes {o['elements']:8d} {o['element_type']}  min quality "
              f"{o['min_quality']:.3f}  {o['time_s']:.2f} s{' (cached)' if o['cached'] else ''}")
        for f in o["files"]:
            print(f"        {f}")
    return 0


def cmd_modes(args) -> int:
    from nlrom.fe.body_model import body_modes, render_body_modes
    from nlrom.mesh import body_meshes

    if getattr(args, "coupled", False):  # cmd_demo calls this with a plain Namespace
        return cmd_coupled_modes(args)
    if args.body is None:
        raise NlromInputError("--body is required (pinion or gear) unless --coupled is given")
    case = load_case(args.case)
    mesh = body_meshes(case, args.dim, args.mesh_dir)[args.body].body
    progress = None if args.json else (lambda message: print(f"  {message}", file=sys.stderr))
    hub = args.hub or "free-rotation"
    modes = body_modes(case, args.body, hub, args.count, mesh=mesh, progress=progress)
    summary = modes.summary()
    if args.png:
        summary["png"] = [str(p) for p in render_body_modes(modes, mesh, args.png)]
    if args.json:
        _print_json(summary)
        return 0
    print(f"{args.body} ({hub}, {mesh.dim}D, {modes.dofs} DoFs): mass {modes.mass_kg:.4f} kg, "
          f"polar inertia {modes.polar_inertia_kg_m2:.6e} kg m^2")
    for k, f in enumerate(modes.frequencies_Hz, start=1):
        print(f"  mode {k:3d}: {f:12.2f} Hz")
    for path in summary.get("png", []):
        print(f"  {path}")
    return 0


def _with_rom_hub(case, hub):
    """The case with ``--hub`` as its ROM hub (None: the case's [rom] hub)."""
    if hub is None:
        return case
    if hub not in ("free-rotation", "bearing"):
        raise NlromInputError(f"--hub {hub}: the ROM's hubs turn; allowed: free-rotation, bearing")
    return dataclasses.replace(case, rom=dataclasses.replace(case.rom, hub=hub))


def _case_and_rom(args):
    """The case and its (cached) ROM at ``--positions`` for the ROM picture verbs."""
    from nlrom.reduction.rom import reduced_model

    case = _with_rom_hub(load_case(args.case), getattr(args, "hub", None))
    progress = None if args.json else (lambda message: print(f"  {message}", file=sys.stderr))
    return case, reduced_model(case, args.positions, args.mesh_dir, progress)[0]


def cmd_coupled_modes(args) -> int:
    from nlrom.reduction.views import coupled_mode_shapes, render_coupled_modes

    if args.dim == 3:
        raise NlromInputError("--dim = 3 with --coupled: allowed: 2 (the NL-ROM reduces 2D spur pairs)")
    case, rom = _case_and_rom(args)
    shapes = coupled_mode_shapes(case, rom, args.position, args.count, args.mesh_dir)
    summary = shapes.summary() | {"png": [str(p) for p in render_coupled_modes(shapes, args.png)] if args.png else []}
    if args.json:
        _print_json(summary)
        return 0
    lines = [f"{case.name}: coupled pair at position {shapes.position} of {shapes.positions} "
             f"(tau = {summary['mesh_position']:.4f}), {rom.coupled_dofs} ROM DoFs"]
    lines += [f"  mode {k:3d}: {f:12.2f} Hz" for k, f in enumerate(summary["coupled_modes_Hz"], start=1)]
    print("\n".join(lines + [f"  {path}" for path in summary["png"]]))
    return 0


def cmd_contact_view(args) -> int:
    from nlrom.reduction.views import contact_view, render_contact_view

    case, rom = _case_and_rom(args)
    view = contact_view(case, rom, args.position, args.mesh_dir)
    summary = view.summary() | {"png": [str(p) for p in render_contact_view(view, args.png)]}
    if args.json:
        _print_json(summary)
        return 0
    lines = [f"{case.name}: position {view.position} of {view.positions}, {len(view.springs)} contact springs "
             f"(k at {view.torque_Nm:g} N m)"]
    lines += [f"  {s['flank']:5s} slot {s['slot']}: k = {s['stiffness_N_per_m']:.4e} N/m" for s in summary["springs"]]
    print("\n".join(lines + [f"  {path}" for path in summary["png"]]))
    return 0


def cmd_stiffness(args) -> int:
    from nlrom.contact.ltca import mesh_stiffness_study

    case = load_case(args.case)
    study = mesh_stiffness_study(case, args.torque, args.positions)
    summary = study.summary()
    if args.png:
        from nlrom.post.contact_figures import plot_mesh_stiffness

        pictures = [str(p) for p in plot_mesh_stiffness(study, args.png, case.name)]
        for entry in summary:
            entry["png"] = pictures
    if args.json:
        _print_json(summary)
        return 0
    print(f"{case.name}: LTCA at {summary[0]['positions']} positions, setup {study.setup_s:.1f} s, "
          f"solve {study.solve_s:.1f} s; ISO 6336 c_gamma_alpha b = {study.iso6336_mesh_stiffness:.4e} N/m")
    for entry in summary:
        for flank in ("drive", "coast"):
            f = entry[flank]
            print(f"  {entry['torque_Nm']:8.1f} N m {flank:5s}: k mean {f['mean_N_per_m']:.4e} N/m, p2p "
                  f"{f['peak_to_peak_N_per_m']:.3e} N/m; STE mean {f['ste_mean_um']:.3f} um, p2p "
                  f"{f['ste_peak_to_peak_um']:.3f} um; pairs {f['pairs_in_contact']}; without the bodies' "
                  f"torsion {f['mean_without_bodies_N_per_m']:.4e} N/m")
        b = entry["compliance_breakdown"]["drive"]
        parts = ", ".join(f"{k} {100 * b[k + '_m_per_N'] / b['total_m_per_N']:.0f} %"
                          for k in ("tooth", "foundation", "body", "contact"))
        print(f"  {'':8s}       pitch-point pair: {b['total_m_per_N']:.4e} m/N ({parts}); single-pair "
              f"stiffness {entry['single_pair_stiffness_N_per_m']['drive']:.4e} N/m")
    plane = summary[0]["plane_model"]
    print(f"  2D bodies: {plane['model']} plane model, plane-strain fraction of the toothed rim "
          + ", ".join(f"{b} {v:.2f}" for b, v in plane["strain_fraction"].items()))
    for path in summary[0].get("png", []):
        print(f"  {path}")
    return 0


def cmd_reduce(args) -> int:
    from nlrom.reduction.rom import reduced_model, rom_path

    case = _with_rom_hub(load_case(args.case), args.hub)
    progress = None if args.json else (lambda message: print(f"  {message}", file=sys.stderr))
    rom, cached = reduced_model(case, args.positions, args.mesh_dir, progress)
    summary = rom.summary() | {"cached": cached, "file": str(rom_path(case, len(rom.positions), args.mesh_dir))}
    from nlrom.dynamics.operators import mesh_mode_frequencies, slot_profile_gaps, stepper_operators

    drive = case.dynamics.pinion_drive
    mesh_mode = mesh_mode_frequencies(stepper_operators(rom, float(rom.torques[0]), slot_gaps=slot_profile_gaps(case, rom),
                                                        pinion_drive=drive))
    summary["mesh_mode_Hz"] = {"torque_Nm": float(rom.torques[0]), "mean": float(mesh_mode.mean()),
                               "min": float(mesh_mode.min()), "max": float(mesh_mode.max()), "pinion_drive": drive}
    if args.json:
        _print_json(summary)
        return 0
    acc = summary["accuracy"]
    print(f"{case.name}: ROM at {summary['positions']} positions, DoFs pinion {rom.pinion.size}, gear "
          f"{rom.gear.size}, coupled {rom.coupled_dofs}; built in {rom.build_s:.1f} s{' (cached)' if cached else ''}")
    for body in ("pinion", "gear"):
        print(f"  {body:6s}: first {10} flexible modes vs full FE at every position: max frequency error "
              f"{acc[body]['max_freq_error_pct']:.2e} %, min MAC {acc[body]['min_mac']:.6f}")
    print("  coupled modes [Hz]: " + ", ".join(f"{f:.1f}" for f in summary["coupled_modes_Hz"]))
    mm = summary["mesh_mode_Hz"]
    held = "pinion hub held" if mm["pinion_drive"] == "speed" else "both rotations free under torque"
    print(f"  mesh mode with the run's boundary conditions ({held}, gear braked), "
          f"{mm['torque_Nm']:g} N m: {mm['mean']:.1f} Hz ({mm['min']:.1f}-{mm['max']:.1f} over the cycle)")
    print(f"  {summary['file']}")
    return 0


def _default_result(case, torque: float | None) -> Path:
    return Path("results") / case.name / (f"run_{torque:g}Nm.h5" if torque is not None else "run_torque_table.h5")


def cmd_run(args) -> int:
    from nlrom.dynamics.run import simulate
    from nlrom.reduction.rom import reduced_model

    case = load_case(args.case)
    torques = [args.torque] if args.torque is not None else list(case.manoeuvre.torques)
    if case.manoeuvre.torque_table:
        if args.torque is not None:
            raise NlromInputError(f"--torque {args.torque:g}: {case.path} has a [manoeuvre] torque_table_Nm; "
                                  "allowed: no --torque")
        torques = [None]
    if not torques:
        raise NlromInputError(f"{case.path}: [manoeuvre] torques_Nm: missing; give --torque")
    if args.output and len(torques) > 1:
        raise NlromInputError("-o: one output file needs one --torque")
    rom, cached = reduced_model(case, None, args.mesh_dir, None if args.quiet else
                                (lambda message: print(f"  {message}", file=sys.stderr)))
    for torque in torques:
        output = Path(args.output) if args.output else _default_result(case, torque)
        path = simulate(case, rom, torque, output, resume=args.resume, force=args.force, progress=not args.quiet)
        print(f"{case.name}: {'torque table' if torque is None else f'{torque:g} N m'} -> {path}")
    return 0


def cmd_campbell(args) -> int:
    from nlrom.dynamics.run import run_campbell
    from nlrom.reduction.rom import reduced_model

    case = load_case(args.case)
    torque, = study_torques(case, args.torque, purpose="run")
    if args.harmonics < 1:
        raise NlromInputError(f"--harmonics = {args.harmonics}: allowed: at least 1")
    rom, _ = reduced_model(case, None, args.mesh_dir, None if args.json else
                           (lambda message: print(f"  {message}", file=sys.stderr)))
    diagram = run_campbell(case, rom, torque, args.harmonics)
    summary = diagram.summary()
    peaks = None
    if args.result:
        from nlrom.post.dte import report

        if not Path(args.result).exists():
            raise NlromInputError(f"--result {args.result}: no such result file")
        peaks = report(args.result).peaks()
        summary["result_peaks"] = peaks
    if args.png:
        from nlrom.post.campbell_figures import plot_campbell

        summary["png"] = [str(p) for p in plot_campbell(diagram, args.png, case.name, peaks)]
    if args.json:
        _print_json(summary)
        return 0
    print(f"{case.name}: Campbell diagram at {torque:g} N m ({diagram.pinion_drive}-driven pinion), "
          f"{summary['speed_range_rpm'][0]:.0f}-{summary['speed_range_rpm'][1]:.0f} rpm")
    for j, mode in enumerate(summary["modes_Hz"], start=1):
        print(f"  mode {j:2d}: {mode['mean']:9.1f} Hz ({mode['min']:.1f}-{mode['max']:.1f} over the cycle), "
              f"share of the static DTE {100 * mode['participation']:6.2f} %")
    for c in summary["crossings"]:
        print(f"  harmonic {c['harmonic']} meets mode {c['mode']} ({c['frequency_Hz']:.0f} Hz) at {c['speed_rpm']:.0f} rpm")
    for path in summary.get("png", []):
        print(f"  {path}")
    return 0


def cmd_report(args) -> int:
    from nlrom.post.dte import plot_report, report

    if not Path(args.file).exists():
        raise NlromInputError(f"{args.file}: no such result file")
    rep = report(args.file)
    summary = rep.summary()
    if args.png:
        summary["png"] = [str(p) for p in plot_report(rep, args.png, Path(args.file).stem)]
    if args.json:
        _print_json(summary)
        return 0
    print(f"{args.file}: {summary['torque_Nm']:g} N m, {summary['speed_range_rpm'][0]:.0f}-"
          f"{summary['speed_range_rpm'][1]:.0f} rpm, {summary['mesh_cycles']} mesh cycles ({summary['status']})")
    print(f"  peak mean DTE {summary['peak_mean_dte_um']:.2f} um at {summary['speed_at_peak_rpm']:.0f} rpm; "
          f"peak-to-peak {summary['peak_p2p_dte_um']:.2f} um; contact loss steps {summary['contact_loss_steps']}; "
          f"impacts {summary['impacts']}; wall {summary['wall_s']:.1f} s")
    for path in summary.get("png", []):
        print(f"  {path}")
    return 0


def cmd_sweep(args) -> int:
    from nlrom.sweep import default_output, load_sweep, run_sweep
    from nlrom.sweep.execute import check_scheduler, plan

    spec = load_sweep(args.sweep)
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    output = Path(args.output) if args.output else default_output(spec)
    if args.dry_run:
        points = plan(spec, output)
        summary = {"sweep": spec.name, "output": str(output), "points": [
            {"index": p.index, "point": p.hash, "values": p.values, "geometry": p.geometry, "error": p.error,
             "case_file": str(p.case_file)} for p in points]}
        if args.json:
            _print_json(summary)
            return 0
        print(f"{spec.name}: {len(points)} points ({spec.study}) -> {output}")
        for p in points:
            print(f"  {p.index:4d} {p.hash} {p.label()}" + (f"  INVALID: {p.error}" if p.error else ""))
        return 0
    say = None if args.json else (lambda text: print(text, file=sys.stderr))
    try:
        outcome = run_sweep(spec, output, args.scheduler, args.workers, args.retry_failed,
                            progress=not (args.quiet or args.json), cache_dir=args.mesh_dir,
                            dashboard_address=None if args.no_dashboard else args.dashboard_address, message=say)
    except KeyboardInterrupt:
        print(f"nlrom sweep: interrupted; {output}/catalogue.csv lists what is done; the same command continues",
              file=sys.stderr)
        return 130
    summary = outcome.summary()
    if args.json:
        _print_json(summary)
    else:
        labels = {p.index: p.label() for p in outcome.points}
        print(f"{spec.name}: {summary['done']} of {summary['points']} points done ({outcome.ran} run now, "
              f"{outcome.skipped} done before), {summary['failed']} failed, {summary['pending']} pending; "
              f"{outcome.wall_s:.1f} s")
        for failure in summary["failures"]:
            print(f"  failed: point {failure['index']} ({labels[failure['index']]}): {failure['error']}")
        for path in summary["catalogue"]:
            print(f"  {path}")
    return 1 if summary["failed"] else 0


def cmd_sweep_report(args) -> int:
    from nlrom.sweep.figures import sweep_figures
    from nlrom.sweep import default_output, load_sweep, read_catalogue

    target = Path(args.sweep)
    if target.is_dir():
        folder = target
    else:
        folder = Path(args.output) if args.output else default_output(load_sweep(target))
    if not (folder / "catalogue.h5").exists():
        raise NlromInputError(f"{folder}: no catalogue.h5 there; run `nlrom sweep` first")
    figures = sweep_figures(folder, args.png)
    rows, attrs = read_catalogue(folder)
    summary = {"sweep": str(attrs["sweep"]), "study": str(attrs["study"]), "catalogue": str(folder / "catalogue.h5"),
               "parameters": attrs["parameters"], "points": len(rows),
               "done": sum(r["status"] == "done" for r in rows), "failed": sum(r["status"] == "failed" for r in rows),
               "figures": [str(p) for p in figures], "rows": rows}
    if args.json:
        _print_json(summary)
        return 0
    headlines = attrs["headlines"][:3]
    print(f"{summary['sweep']} ({summary['study']}): {summary['done']} of {summary['points']} points done, "
          f"{summary['failed']} failed")
    print("  " + "  ".join(f"{c:>14s}" for c in ["index", "status"] + attrs["parameters"] + headlines))
    for r in rows:
        cells = [str(r["index"]), r["status"]] + [f"{r[c]:g}" if isinstance(r[c], float) else str(r[c])
                                                  for c in attrs["parameters"] + headlines]
        print("  " + "  ".join(f"{c:>14s}" for c in cells))
    for path in summary["figures"]:
        print(f"  {path}")
    return 0


def cmd_demo(args) -> int:
    """The whole chain on the demo case: geometry, meshes, modes of both bodies, loaded tooth
    contact (STE, mesh stiffness), the Craig-Bampton NL-ROM and the speed-up run with its DTE
    report (spectrogram and mean DTE vs speed), with pictures."""
    from importlib.resources import files

    demo = str(files("nlrom") / "data" / "demo.toml")  # package data: works from any folder, editable or not
    output = Path(args.output)
    start = time.perf_counter()
    cmd_geometry(argparse.Namespace(case=demo, json=False))
    cmd_mesh(argparse.Namespace(case=demo, dim=None, mesh_dir=args.mesh_dir, format=[], json=False, verbose=False))
    for body in ("pinion", "gear"):
        cmd_modes(argparse.Namespace(case=demo, body=body, hub="free-rotation", count=6, dim=None, coupled=False,
                                     mesh_dir=args.mesh_dir, png=str(output / "modes"), json=False))
    from nlrom.contact.ltca import contact_setup, mesh_stiffness_study
    from nlrom.mesh import body_meshes
    from nlrom.post.contact_figures import plot_mesh_stiffness
    from nlrom.reduction.rom import reduced_model

    case = load_case(demo)
    meshes = {k: r.body for k, r in body_meshes(case, 2, args.mesh_dir).items()}
    study = mesh_stiffness_study(case, setup=contact_setup(case, meshes))
    for entry in study.summary():
        d = entry["drive"]
        print(f"stiffness {entry['torque_Nm']:g} N m: mean {d['mean_N_per_m']:.4e} N/m, p2p "
              f"{d['peak_to_peak_N_per_m']:.3e} N/m, STE {d['ste_mean_um']:.3f} um "
              f"(ISO 6336 {entry['iso6336_mesh_stiffness_N_per_m']:.4e} N/m)")
    plot_mesh_stiffness(study, output / "stiffness", case.name)
    rom, _ = reduced_model(case, None, args.mesh_dir)
    accuracy = rom.accuracy()
    print(f"ROM: {len(rom.positions)} positions, {rom.coupled_dofs} coupled DoFs, max frequency error "
          f"{max(a['max_freq_error_pct'] for a in accuracy.values()):.1e} %, min MAC "
          f"{min(a['min_mac'] for a in accuracy.values()):.6f}, lowest coupled mode {rom.coupled_modes_Hz[0]:.0f} Hz")
    from nlrom.dynamics.run import simulate

    for torque in case.manoeuvre.torques:  # the speed-up, its DTE report and the spectrogram
        result = simulate(case, rom, torque, output / f"run_{torque:g}Nm.h5", force=True)
        cmd_report(argparse.Namespace(file=str(result), png=str(output / "dynamics"), json=False))
    print(f"demo done in {time.perf_counter() - start:.1f} s; pictures in {output}/modes, {output}/stiffness "
          f"and {output}/dynamics")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nlrom", description="Nonlinear dynamics of gear pairs.")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    parser.add_argument("--max-memory-GiB", type=float, default=None, help="refuse meshes whose estimated memory "
                        "exceeds this (default: 80 %% of the machine's memory)")
    verbs = parser.add_subparsers(dest="verb", required=True)

    p = verbs.add_parser("geometry", help="derived gear and pair quantities")
    p.add_argument("case")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_geometry)

    p = verbs.add_parser("mesh", help="gmsh tooth-and-web meshes of both bodies")
    p.add_argument("case")
    p.add_argument("--dim", type=int, choices=(2, 3), default=None, help="default: the case's [mesh] dim")
    p.add_argument("--format", action="append", default=[], metavar="EXT",
                   help="extra meshio format by extension (inp, bdf, vtk, ...); repeatable")
    p.add_argument("--mesh-dir", default="meshes")
    p.add_argument("--json", action="store_true")
    p.add_argument("--verbose", action="store_true", help="show gmsh's messages")
    p.set_defaults(run=cmd_mesh)

    p = verbs.add_parser("modes", help="natural modes of one body (or of the coupled pair), with off-screen PNGs")
    p.add_argument("case")
    p.add_argument("--body", choices=("pinion", "gear"), help="required unless --coupled")
    p.add_argument("--coupled", action="store_true",
                   help="modes of the coupled pair's NL-ROM at one mesh position, expanded to both meshes")
    p.add_argument("--position", type=int, default=0, metavar="Z",
                   help="with --coupled: mesh position index 0..N-1 (tau = Z / N)")
    p.add_argument("--positions", type=int, default=None, help="with --coupled: ROM positions per cycle "
                   "(default [rom])")
    p.add_argument("--hub", choices=("fixed", "free-rotation", "bearing"), default=None,
                   help="central node: all held, only the rotation free (default; with --coupled: [rom] hub), or on the [lumped] bearing springs")
    p.add_argument("--count", type=int, default=10)
    p.add_argument("--dim", type=int, choices=(2, 3), default=None)
    p.add_argument("--mesh-dir", default="meshes")
    p.add_argument("--png", metavar="DIR", help="render every mode off-screen into DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_modes)

    from nlrom.lumped.cli import add_parser as add_lumped_parser
    add_lumped_parser(verbs)

    p = verbs.add_parser("stiffness", help="loaded tooth contact: STE and mesh stiffness, drive and coast")
    p.add_argument("case")
    p.add_argument("--torque", type=float, nargs="+", metavar="T", help="pinion torques in N m "
                   "(default: the case's [contact] torques_Nm)")
    p.add_argument("--positions", type=int, default=None, help="mesh positions per cycle (default [rom])")
    p.add_argument("--png", metavar="DIR", help="write the figures into DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_stiffness)

    p = verbs.add_parser("reduce", help="Craig-Bampton NL-ROM of the pair at N mesh positions")
    p.add_argument("case")
    p.add_argument("--positions", type=int, default=None, help="mesh positions per cycle (default [rom])")
    p.add_argument("--hub", choices=("free-rotation", "bearing"), default=None,
                   help="hubs of both bodies (default [rom] hub): translations held or on the [lumped] bearing springs")
    p.add_argument("--mesh-dir", default="meshes")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_reduce)

    p = verbs.add_parser("contact-view", help="contact nodes, springs and auxiliary nodes of one ROM position (PNG)")
    p.add_argument("case")
    p.add_argument("--position", type=int, default=0, metavar="Z", help="mesh position index 0..N-1 (tau = Z / N)")
    p.add_argument("--positions", type=int, default=None, help="ROM positions per cycle (default [rom])")
    p.add_argument("--mesh-dir", default="meshes")
    p.add_argument("--png", metavar="DIR", required=True, help="write the pictures into DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_contact_view)

    p = verbs.add_parser("run", help="NL-ROM speed-up run: DTE with contact loss and vibro-impacts (HDF5)")
    p.add_argument("case")
    p.add_argument("--torque", type=float, default=None, help="pinion torque in N m (default: the case's)")
    p.add_argument("-o", "--output", default=None, help="result file (default results/<case>/run_<T>Nm.h5)")
    p.add_argument("--resume", action="store_true", help="continue a run that died from its last checkpoint")
    p.add_argument("--force", action="store_true", help="overwrite a finished result")
    p.add_argument("--mesh-dir", default="meshes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_run)

    p = verbs.add_parser("campbell", help="Campbell diagram: coupled-ROM modes over the mesh cycle vs mesh harmonics")
    p.add_argument("case")
    p.add_argument("--torque", type=float, default=None, help="pinion torque in N m (default: the case's first)")
    p.add_argument("--harmonics", type=int, default=6, help="mesh harmonics drawn and crossed (default 6)")
    p.add_argument("--result", default=None, metavar="FILE", help="draw this run's DTE peaks on the diagram")
    p.add_argument("--png", metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.add_argument("--mesh-dir", default="meshes")
    p.set_defaults(run=cmd_campbell)

    p = verbs.add_parser("report", help="DTE metrics and figures of a run")
    p.add_argument("file")
    p.add_argument("--png", metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_report)

    p = verbs.add_parser("sweep", help="run every point of a sweep file on Dask (LocalCluster or --scheduler)")
    p.add_argument("sweep", metavar="SWEEP.toml")
    p.add_argument("-o", "--output", default=None, metavar="DIR", help="sweep folder (default results/sweeps/<name>)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="send the tasks to this existing Dask cluster (default: a LocalCluster on this machine)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes, one thread each (default 2)")
    p.add_argument("--retry-failed", action="store_true", help="run the points that failed before again")
    p.add_argument("--mesh-dir", default="meshes",
                   help="mesh/ROM cache to copy a matching ROM from (default meshes)")
    p.add_argument("--dashboard-address", default=":8787", help="LocalCluster dashboard address (default :8787)")
    p.add_argument("--no-dashboard", action="store_true", help="LocalCluster without the dashboard")
    p.add_argument("--dry-run", action="store_true", help="expand and write the points, run nothing")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_sweep)

    p = verbs.add_parser("sweep-report", help="catalogue and figures of a sweep: headlines vs parameters, spectrograms")
    p.add_argument("sweep", metavar="SWEEP.toml|DIR", help="the sweep file or its output folder")
    p.add_argument("-o", "--output", default=None, metavar="DIR", help="the sweep folder when not the default")
    p.add_argument("--png", default=None, metavar="DIR", help="figure folder (default <sweep folder>/figures)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=cmd_sweep_report)

    p = verbs.add_parser("demo", help="run the main job on the embedded demo case")
    p.add_argument("--mesh-dir", default="meshes")
    p.add_argument("--output", default="results/demo", help="folder for the demo's pictures")
    p.set_defaults(run=cmd_demo)
    return parser


def main(argv=None) -> int:
    """The one error boundary: bad input or files exit 2 with one line naming the file, key or
    value; a run that diverges exits 3 with the time, speed and what to change; anything else is
    an internal error, exit 1 with one line (the traceback with ``--debug``)."""
    args = build_parser().parse_args(argv)
    import logging
    import os

    logging.basicConfig(format="nlrom: %(message)s", level=logging.WARNING)  # the library's notices, one line each
    if args.max_memory_GiB is not None and not args.max_memory_GiB > 0:
        print(f"nlrom: error: --max-memory-GiB = {args.max_memory_GiB}: allowed: positive values", file=sys.stderr)
        return EXIT_BAD_INPUT
    previous = os.environ.get("NLROM_MAX_MEMORY_GIB")
    if args.max_memory_GiB is not None:  # read by nlrom.mesh.estimate, for this call only
        os.environ["NLROM_MAX_MEMORY_GIB"] = str(args.max_memory_GiB)
    try:
        return _run_verb(args)
    finally:
        if previous is None:
            os.environ.pop("NLROM_MAX_MEMORY_GIB", None)
        else:
            os.environ["NLROM_MAX_MEMORY_GIB"] = previous


def _run_verb(args) -> int:
    from nlrom.dynamics.run import RunDiverged

    try:
        return args.run(args)
    except NlromInputError as err:
        print(f"nlrom {args.verb}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except RunDiverged as err:
        print(f"nlrom {args.verb}: diverged: {err}", file=sys.stderr)
        return EXIT_DIVERGED
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"nlrom {args.verb}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as err:  # noqa: BLE001 - the boundary: one line, the traceback on request
        if args.debug:
            raise
        print(f"nlrom {args.verb}: internal error: {type(err).__name__}: {err} (run again with --debug for the "
              "traceback)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
