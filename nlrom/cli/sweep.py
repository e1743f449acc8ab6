"""``nlrom sweep`` and ``sweep-report``: every point of a sweep file as Dask tasks, their
catalogue and figures."""

from __future__ import annotations

import sys
from pathlib import Path

from nlrom.errors import NlromInputError
from nlrom.cli.common import JSON, MESH_DIR, bounded, print_json


def register(verbs) -> None:
    p = verbs.add_parser(
        "sweep", parents=[MESH_DIR, JSON], help="run every point of a sweep file on Dask (LocalCluster or --scheduler)"
    )
    p.add_argument("sweep", metavar="SWEEP.toml")
    p.add_argument("-o", "--output", default=None, metavar="DIR", help="sweep folder (default results/sweeps/<name>)")
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="send the tasks to this existing Dask cluster (default: a LocalCluster on this machine)",
    )
    p.add_argument(
        "--workers",
        type=bounded(int, 1, 256),
        default=2,
        help="LocalCluster worker processes, one thread each (default 2)",
    )
    p.add_argument("--retry-failed", action="store_true", help="run the points that failed before again")
    p.add_argument("--dashboard-address", default=":8787", help="LocalCluster dashboard address (default :8787)")
    p.add_argument("--no-dashboard", action="store_true", help="LocalCluster without the dashboard")
    p.add_argument("--dry-run", action="store_true", help="expand and write the points, run nothing")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_sweep)

    p = verbs.add_parser(
        "sweep-report", parents=[JSON], help="catalogue and figures of a sweep: headlines vs parameters, spectrograms"
    )
    p.add_argument("sweep", metavar="SWEEP.toml|DIR", help="the sweep file or its output folder")
    p.add_argument("-o", "--output", default=None, metavar="DIR", help="the sweep folder when not the default")
    p.add_argument("--png", default=None, metavar="DIR", help="figure folder (default <sweep folder>/figures)")
    p.set_defaults(run=cmd_sweep_report)


def cmd_sweep(args) -> int:
    from nlrom.sweep import default_output, load_sweep, run_sweep
    from nlrom.sweep.execute import check_scheduler, plan

    spec = load_sweep(args.sweep)
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    output = Path(args.output) if args.output else default_output(spec)
    if args.dry_run:
        points = plan(spec, output)
        summary = {
            "sweep": spec.name,
            "output": str(output),
            "points": [
                {
                    "index": p.index,
                    "point": p.hash,
                    "values": p.values,
                    "geometry": p.geometry,
                    "error": p.error,
                    "case_file": str(p.case_file),
                }
                for p in points
            ],
        }
        if args.json:
            print_json(summary)
            return 0
        print(f"{spec.name}: {len(points)} points ({spec.study}) -> {output}")
        for p in points:
            print(f"  {p.index:4d} {p.hash} {p.label()}" + (f"  INVALID: {p.error}" if p.error else ""))
        return 0
    say = None if args.json else (lambda text: print(text, file=sys.stderr))
    try:
        outcome = run_sweep(
            spec,
            output,
            args.scheduler,
            args.workers,
            args.retry_failed,
            progress=not (args.quiet or args.json),
            cache_dir=args.mesh_dir,
            dashboard_address=None if args.no_dashboard else args.dashboard_address,
            message=say,
            dask_logs=args.debug,
        )
    except KeyboardInterrupt:
        print(
            f"nlrom sweep: interrupted; {output}/catalogue.csv lists what is done; the same command continues",
            file=sys.stderr,
        )
        return 130
    summary = outcome.summary()
    if args.json:
        print_json(summary)
    else:
        labels = {p.index: p.label() for p in outcome.points}
        print(
            f"{spec.name}: {summary['done']} of {summary['points']} points done ({outcome.ran} run now, "
            f"{outcome.skipped} done before), {summary['failed']} failed, {summary['pending']} pending; "
            f"{outcome.wall_s:.1f} s"
        )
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
    summary = {
        "sweep": str(attrs["sweep"]),
        "study": str(attrs["study"]),
        "catalogue": str(folder / "catalogue.h5"),
        "parameters": attrs["parameters"],
        "points": len(rows),
        "done": sum(r["status"] == "done" for r in rows),
        "failed": sum(r["status"] == "failed" for r in rows),
        "figures": [str(p) for p in figures],
        "rows": rows,
    }
    if args.json:
        print_json(summary)
        return 0
    headlines = attrs["headlines"][:3]
    print(
        f"{summary['sweep']} ({summary['study']}): {summary['done']} of {summary['points']} points done, "
        f"{summary['failed']} failed"
    )
    print("  " + "  ".join(f"{c:>14s}" for c in ["index", "status"] + attrs["parameters"] + headlines))
    for r in rows:
        cells = [str(r["index"]), r["status"]] + [
            f"{r[c]:g}" if isinstance(r[c], float) else str(r[c]) for c in attrs["parameters"] + headlines
        ]
        print("  " + "  ".join(f"{c:>14s}" for c in cells))
    for path in summary["figures"]:
        print(f"  {path}")
    return 0
