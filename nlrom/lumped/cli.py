"""``nlrom lumped CASE --study runup|stiffness [--png DIR] [--json]``.

Only argparse and the case loader are imported here; numba, scipy and matplotlib are imported
inside the handler so that ``nlrom --help`` stays fast.
"""
from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

STUDIES = ("runup", "stiffness")


def add_parser(verbs) -> None:
    """Register the ``lumped`` verb on the ``nlrom`` sub-parsers."""
    p = verbs.add_parser("lumped", help="lumped 6-DOF helical pair studies (run-up, mesh stiffness)")
    p.add_argument("case")
    p.add_argument("--study", choices=STUDIES, default="runup")
    p.add_argument("--png", metavar="DIR", default=None, help="write the study's figures into DIR")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.add_argument("--torque", type=float, default=None, metavar="NM",
                   help="pinion torque (default: the case's first [manoeuvre] torque)")
    p.add_argument("--half-backlash-um", type=float, default=None, metavar="UM",
                   help="half backlash b along the tooth normal (default: from the case)")
    p.add_argument("--steps-per-period", type=int, default=50,
                   help="time steps per period of the highest natural or mesh frequency (default 50)")
    p.set_defaults(run=run_lumped)


def _check_options(args) -> None:
    from nlrom.case import NlromInputError

    if args.torque is not None and not args.torque > 0:
        raise NlromInputError(f"--torque {args.torque:g}: must be > 0 (N m)")
    if args.half_backlash_um is not None and not args.half_backlash_um >= 0:
        raise NlromInputError(f"--half-backlash-um {args.half_backlash_um:g}: must be >= 0")
    if not 8 <= args.steps_per_period <= 10000:
        raise NlromInputError(f"--steps-per-period {args.steps_per_period}: allowed 8 to 10000")


def run_lumped(args) -> int:
    from nlrom.case import load_case

    _check_options(args)
    case = load_case(args.case)
    start = time.perf_counter()
    if args.study == "stiffness":
        from nlrom.lumped.studies import stiffness_summary

        summary, figure_data = stiffness_summary(case), None
    else:
        from nlrom.lumped.runup import run_up

        half_backlash = None if args.half_backlash_um is None else args.half_backlash_um * 1e-6
        runup = run_up(case, torque=args.torque, half_backlash=half_backlash,
                       steps_per_period=args.steps_per_period)
        summary, figure_data = runup.summary(), runup
    summary["wall_s"] = time.perf_counter() - start
    if args.png:
        summary["figures"] = _write_figures(args.study, case, figure_data, Path(args.png))
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    if args.study == "stiffness":
        print(f"mesh stiffness ({summary['source']}, {summary['direction']}): mean {summary['mean_N_per_m']:.4g} N/m,"
              f" peak-to-peak {summary['peak_to_peak_N_per_m']:.4g} N/m")
    else:
        print(f"run-up {case.name}: peak {summary['peak_amplitude']:.3f} um ({summary['amplitude_quantity']}) at "
              f"{summary['peak_speed_rpm']:.0f} rpm, -3 dB band {summary['band_rpm'][0]:.0f} to "
              f"{summary['band_rpm'][1]:.0f} rpm, {summary['contact_loss_events']} gap-edge crossings, "
              f"{summary['wall_s']:.1f} s")
    for f in summary.get("figures", []):
        print(f"  {f}")
    return 0


def _write_figures(study, case, runup, folder: Path) -> list[str]:
    from nlrom.post.lumped_figures import runup_figure, stiffness_figure

    folder.mkdir(parents=True, exist_ok=True)
    target = folder / f"{case.name}_{study}.png"
    fd, temporary = tempfile.mkstemp(suffix=".png", dir=folder, prefix=".partial_")
    os.close(fd)
    try:
        if study == "stiffness":
            stiffness_figure(case, temporary)
        else:
            runup_figure(runup, temporary)
        os.replace(temporary, target)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)
    return [str(target)]
