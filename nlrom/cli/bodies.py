"""``nlrom geometry``, ``mesh``, ``modes`` (one body or the coupled ROM pair) and
``contact-view``: the gear bodies, their meshes and modes, and the ROM's pictures."""

from __future__ import annotations


from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.cli.common import CASE, JSON, MESH_DIR, PNG, bounded, print_json, progress_printer


def register(verbs) -> None:
    p = verbs.add_parser("geometry", parents=[CASE, JSON], help="derived gear and pair quantities")
    p.set_defaults(run=cmd_geometry)

    p = verbs.add_parser("mesh", parents=[CASE, MESH_DIR, JSON], help="gmsh tooth-and-web meshes of both bodies")
    p.add_argument("--dim", type=int, choices=(2, 3), default=None, help="default: the case's [mesh] dim")
    p.add_argument(
        "--format",
        action="append",
        default=[],
        metavar="EXT",
        help="extra meshio format by extension (inp, bdf, vtk, ...); repeatable",
    )
    p.add_argument("--verbose", action="store_true", help="show gmsh's messages")
    p.set_defaults(run=cmd_mesh)

    p = verbs.add_parser(
        "modes",
        parents=[CASE, MESH_DIR, PNG, JSON],
        help="natural modes of one body (or of the coupled pair), with off-screen PNGs",
    )
    p.add_argument("--body", choices=("pinion", "gear"), help="required unless --coupled")
    p.add_argument(
        "--coupled",
        action="store_true",
        help="modes of the coupled pair's NL-ROM at one mesh position, expanded to both meshes",
    )
    p.add_argument(
        "--position",
        type=bounded(int, 0),
        default=0,
        metavar="Z",
        help="with --coupled: mesh position index 0..N-1 (tau = Z / N)",
    )
    p.add_argument(
        "--positions",
        type=bounded(int, 1),
        default=None,
        help="with --coupled: ROM positions per cycle (default [rom])",
    )
    p.add_argument(
        "--hub",
        choices=("fixed", "free-rotation", "bearing"),
        default=None,
        help="central node: all held, only the rotation free (default; with --coupled: [rom] hub), "
        "or on the [lumped] bearing springs",
    )
    p.add_argument("--count", type=bounded(int, 1, 500), default=10, help="modes to compute (default 10)")
    p.add_argument(
        "--dim",
        type=int,
        choices=(2, 3),
        default=None,
        help="2D (tri6) or 3D (tet10) body mesh (default: the case's [mesh] dim; with --coupled only that one)",
    )
    p.set_defaults(run=cmd_modes)

    p = verbs.add_parser(
        "contact-view",
        parents=[CASE, MESH_DIR, JSON],
        help="contact nodes, springs and auxiliary nodes of one ROM position (PNG)",
    )
    p.add_argument(
        "--position", type=bounded(int, 0), default=0, metavar="Z", help="mesh position index 0..N-1 (tau = Z / N)"
    )
    p.add_argument("--positions", type=bounded(int, 1), default=None, help="ROM positions per cycle (default [rom])")
    p.add_argument("--png", metavar="DIR", required=True, help="write the pictures into DIR")
    p.set_defaults(run=cmd_contact_view)


def geometry_lines(summary: dict) -> list[str]:
    lines = []
    for body in ("pinion", "gear"):
        g = summary[body]
        lines.append(
            f"{body:7s} z = {g['teeth']:4d}  r_b = {g['base_radius_mm']:9.4f} mm  r = "
            f"{g['pitch_radius_mm']:9.4f} mm  r_a = {g['tip_radius_mm']:9.4f} mm  r_f = "
            f"{g['root_radius_mm']:9.4f} mm  s_a = {g['tip_thickness_mm']:.3f} mm"
        )
    p = summary["pair"]
    lines.append(
        f"pair    a = {p['centre_distance_mm']:.4f} mm  alpha_w = {p['working_pressure_angle_deg']:.4f} deg"
        f"  eps_alpha = {p['transverse_contact_ratio']:.4f}  eps_beta = {p['overlap_ratio']:.4f}"
        f"  j_bt = {p['backlash_line_of_action_um']:.2f} um"
    )
    return lines


def cmd_geometry(args) -> int:
    from nlrom.geometry import geometry_summary, pair_geometry

    summary = geometry_summary(pair_geometry(load_case(args.case)))
    if args.json:
        print_json(summary)
    else:
        print("\n".join(geometry_lines(summary)))
    return 0


def mesh_summary(reports: dict) -> dict:
    """The ``nlrom mesh --json`` numbers of :func:`nlrom.mesh.body_meshes`' reports."""
    out = {}
    for name, report in reports.items():
        body = report.body
        out[name] = {
            "nodes": len(body.nodes),
            "elements": len(body.elements),
            "element_type": body.element_type,
            "dim": body.dim,
            "dofs": body.nodes.size,
            "teeth": body.teeth,
            "nodes_per_sector": body.nodes_per_sector,
            "min_quality": report.min_quality,
            "files": [str(f) for f in report.files],
            "cached": report.cached,
            "time_s": report.seconds,
        }
    return out


def mesh_lines(out: dict) -> list[str]:
    lines = []
    for name, o in out.items():
        lines.append(
            f"{name:7s} {o['nodes']:8d} nodes {o['elements']:8d} {o['element_type']}  min quality "
            f"{o['min_quality']:.3f}  {o['time_s']:.2f} s{' (cached)' if o['cached'] else ''}"
        )
        lines += [f"        {f}" for f in o["files"]]
    return lines


def cmd_mesh(args) -> int:
    from nlrom.mesh import body_meshes

    formats = ["msh", "vtu", *[f for f in args.format if f not in ("msh", "vtu")]]
    out = mesh_summary(body_meshes(load_case(args.case), args.dim, args.mesh_dir, formats, verbose=args.verbose))
    if args.json:
        print_json(out)
    else:
        print("\n".join(mesh_lines(out)))
    return 0


def modes_lines(body: str, hub: str, dim: int, summary: dict) -> list[str]:
    lines = [
        f"{body} ({hub}, {dim}D, {summary['dofs']} DoFs): mass {summary['mass_kg']:.4f} kg, "
        f"polar inertia {summary['polar_inertia_kg_m2']:.6e} kg m^2"
    ]
    lines += [f"  mode {k:3d}: {f:12.2f} Hz" for k, f in enumerate(summary["frequencies_Hz"], start=1)]
    return lines + [f"  {path}" for path in summary.get("png", [])]


def cmd_modes(args) -> int:
    from nlrom.fe.body_model import body_modes, render_body_modes
    from nlrom.mesh import body_meshes

    if args.coupled:
        return cmd_coupled_modes(args)
    if args.body is None:
        raise NlromInputError("--body is required (pinion or gear) unless --coupled is given")
    case = load_case(args.case)
    mesh = body_meshes(case, args.dim, args.mesh_dir)[args.body].body
    hub = args.hub or "free-rotation"
    modes = body_modes(case, args.body, hub, args.count, mesh=mesh, progress=progress_printer(args.json))
    summary = modes.summary()
    if args.png:
        summary["png"] = [str(p) for p in render_body_modes(modes, mesh, args.png)]
    if args.json:
        print_json(summary)
    else:
        print("\n".join(modes_lines(args.body, hub, mesh.dim, summary)))
    return 0


def with_rom_hub(case, hub):
    """The case with ``--hub`` as its ROM hub (None: the case's [rom] hub)."""
    if hub is None:
        return case
    if hub not in ("free-rotation", "bearing"):
        raise NlromInputError(f"--hub {hub}: the ROM's hubs turn; allowed: free-rotation, bearing")
    return case.with_values({"rom.hub": hub})


def _case_and_rom(args):
    """The case and its (cached) ROM at ``--positions`` for the ROM picture verbs."""
    from nlrom.reduction.rom import reduced_model

    case = with_rom_hub(load_case(args.case), getattr(args, "hub", None))
    return case, reduced_model(case, args.positions, args.mesh_dir, progress_printer(args.json))[0]


def cmd_coupled_modes(args) -> int:
    from nlrom.reduction.views import coupled_mode_shapes, render_coupled_modes

    case, rom = _case_and_rom(args)
    if args.dim is not None and args.dim != case.mesh.dim:
        raise NlromInputError(
            f"--dim = {args.dim} with --coupled: the pair is reduced on its case's bodies; allowed: "
            f"{case.mesh.dim} ([mesh] dim of {case.path}) or no --dim"
        )
    shapes = coupled_mode_shapes(case, rom, args.position, args.count, args.mesh_dir)
    summary = shapes.summary() | {"png": [str(p) for p in render_coupled_modes(shapes, args.png)] if args.png else []}
    if args.json:
        print_json(summary)
        return 0
    lines = [
        f"{case.name}: coupled pair at position {shapes.position} of {shapes.positions} "
        f"(tau = {summary['mesh_position']:.4f}), {rom.coupled_dofs} ROM DoFs"
    ]
    lines += [f"  mode {k:3d}: {f:12.2f} Hz" for k, f in enumerate(summary["coupled_modes_Hz"], start=1)]
    print("\n".join(lines + [f"  {path}" for path in summary["png"]]))
    return 0


def cmd_contact_view(args) -> int:
    from nlrom.reduction.views import contact_view, render_contact_view

    case, rom = _case_and_rom(args)
    view = contact_view(case, rom, args.position, args.mesh_dir)
    summary = view.summary() | {"png": [str(p) for p in render_contact_view(view, args.png)]}
    if args.json:
        print_json(summary)
        return 0
    lines = [
        f"{case.name}: position {view.position} of {view.positions}, {len(view.springs)} contact springs "
        f"(k at {view.torque_Nm:g} N m)"
    ]
    lines += [f"  {s['flank']:5s} slot {s['slot']}: k = {s['stiffness_N_per_m']:.4e} N/m" for s in summary["springs"]]
    print("\n".join(lines + [f"  {path}" for path in summary["png"]]))
    return 0
