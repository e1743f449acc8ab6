"""``nlrom lumped CASE --study runup|stiffness|backlash|rms-map|bifurcation|lyapunov|cloud|spectrum [--png DIR] [--json]``.

Sweeps (``rms-map``, ``bifurcation``, ``lyapunov``, ``cloud``) run their independent points on
``--workers`` processes (default 2). Grids are ``LO:HI:N`` (N points, ends included); the
defaults are coarse so that a run stays near a minute on a 2-core laptop.

Only argparse and the case loader are imported here; numba, scipy and matplotlib are imported
inside the handler so that ``nlrom --help`` stays fast.
"""

from __future__ import annotations

import time
from pathlib import Path

from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.cli.common import CASE, JSON, PNG, TORQUE, bounded, grid, number_list, plain, print_json
from nlrom.units import SUFFIX_TO_SI

STUDIES = ("runup", "stiffness", "backlash", "rms-map", "bifurcation", "lyapunov", "cloud", "spectrum")
SWEEP_STUDIES = ("bifurcation", "lyapunov", "cloud")
DEFAULT_OMEGA = {"bifurcation": "1.0:2.25:126", "lyapunov": "1.0:2.25:51", "cloud": "1.0:2.25:26"}
DEFAULT_FLUCTUATION = "0.0:0.5:11"
OMEGA_GRID = grid()
RPM = SUFFIX_TO_SI["rpm"]  #: rad/s per rpm


def register(verbs) -> None:
    p = verbs.add_parser(
        "lumped",
        parents=[CASE, PNG, JSON],
        help="lumped helical pair studies (run-up, stiffness, RMS maps, bifurcation, Lyapunov, clouds)",
    )
    p.add_argument(
        "--study",
        choices=STUDIES,
        default="runup",
        help="what to compute (default runup): the run-up envelope, mesh stiffness over a cycle, the backlash "
        "study, an RMS map over speed and torque, a bifurcation diagram, Lyapunov exponents, amplitude clouds "
        "or a spectrum at one speed (docs/lumped.md)",
    )
    p.add_argument(
        "--torque",
        type=TORQUE,
        default=None,
        metavar="NM",
        help="pinion torque (default: the case's first [manoeuvre] torque)",
    )
    p.add_argument(
        "--half-backlash-um",
        type=bounded(float, 0.0, unit="um"),
        default=None,
        metavar="UM",
        help="half backlash b along the tooth normal (default: from the case; backlash study: "
        "the one b to run instead of [Backside-6DOF]'s 4, 8, 10, 12)",
    )
    p.add_argument(
        "--run-down",
        action="store_true",
        help="runup: play the manoeuvre backwards (end speed down to start speed at -alpha)",
    )
    p.add_argument(
        "--steps-per-period",
        type=bounded(int, 8, 10000),
        default=50,
        help="time steps per period of the highest natural or mesh frequency (default 50)",
    )
    p.add_argument("--workers", type=bounded(int, 1, 64), default=2, help="processes for the sweeps (default 2)")
    p.add_argument(
        "--speed-rpm",
        type=bounded(float, 0.0, low_open=True, unit="rpm"),
        default=None,
        help="spectrum: constant pinion speed (default: the manoeuvre's end speed)",
    )
    p.add_argument(
        "--speeds-rpm",
        type=grid(),
        default=None,
        metavar="LO:HI:N",
        help="rms-map speeds (default: 40 over the case's manoeuvre range)",
    )
    p.add_argument(
        "--torques-nm",
        type=number_list(unit="N m"),
        default=None,
        metavar="T1,T2,..",
        help="rms-map torques (default: the case's [manoeuvre] torques_Nm)",
    )
    p.add_argument(
        "--excitation",
        choices=("stiffness", "impact", "combined"),
        default=None,
        help="excitation of the pair model (default: the case's [lumped] excitation)",
    )
    p.add_argument(
        "--omega",
        type=OMEGA_GRID,
        default=None,
        metavar="LO:HI:N",
        help="bifurcation/lyapunov/cloud Omega_h grid (default: "
        + ", ".join(f"{k} {v}" for k, v in DEFAULT_OMEGA.items())
        + ")",
    )
    p.add_argument(
        "--fluctuation",
        type=grid(0.0, inclusive=True, below=1.0),
        default=DEFAULT_FLUCTUATION,
        metavar="LO:HI:N",
        help=f"cloud stiffness fluctuation grid k_k (default {DEFAULT_FLUCTUATION})",
    )
    p.add_argument(
        "--model",
        choices=("torsional", "6dof"),
        default="torsional",
        help="bifurcation/lyapunov/cloud model: [Friction-5DOF]'s non-dimensional torsional equation "
        "(default) or the lumped pair at constant speed (with the case's tooth friction and "
        "STE: [Friction-5DOF]'s 5-DOF model)",
    )
    p.add_argument(
        "--transient-periods", type=bounded(int, 1, 100000), default=None, help="periods discarded per sweep point"
    )
    p.add_argument(
        "--sample-periods", type=bounded(int, 1, 100000), default=None, help="Poincare samples per sweep point"
    )
    p.add_argument(
        "--intervals", type=bounded(int, 10, 100000), default=300, help="Lyapunov renormalisation intervals (periods)"
    )
    p.set_defaults(run=run_lumped)


def run_lumped(args) -> int:
    case = load_case(args.case)
    if args.excitation is not None:
        case = case.with_values({"lumped.excitation": args.excitation})
    start = time.perf_counter()
    if args.study == "stiffness":
        from nlrom.lumped.studies import stiffness_summary

        summary, figure_data = stiffness_summary(case), None
    elif args.study == "backlash":
        from nlrom.lumped.studies import backlash_study

        if args.png:
            raise NlromInputError(
                "--png: the backlash study draws no figures yet; allowed: --json or the text "
                "summary (run --study runup --half-backlash-um B --png DIR for one b)"
            )
        values = (4.0, 8.0, 10.0, 12.0) if args.half_backlash_um is None else (args.half_backlash_um,)
        summary, figure_data = backlash_study(case, half_backlash_um=values, torque=args.torque), None
    elif args.study == "rms-map":
        summary = _rms_map(args, case)
        figure_data = summary
    elif args.study in SWEEP_STUDIES:
        summary = _nonlinear_sweep(args, case)
        figure_data = summary
    elif args.study == "spectrum":
        summary = _spectrum(args, case)
        figure_data = summary
    else:
        from nlrom.lumped.runup import run_up

        half_backlash = None if args.half_backlash_um is None else args.half_backlash_um * 1e-6
        runup = run_up(
            case,
            torque=args.torque,
            half_backlash=half_backlash,
            steps_per_period=args.steps_per_period,
            direction="down" if args.run_down else "up",
        )
        summary, figure_data = runup.summary(), runup
    summary["wall_s"] = time.perf_counter() - start
    if args.png:
        summary["figures"] = _write_figures(args.study, case, figure_data, Path(args.png))
    if args.json:
        print_json(summary)
        return 0
    if args.study == "spectrum":
        h = summary["mesh_harmonics_m_s2"]
        print(
            f"spectrum {case.name} at {summary['speed_rpm']:.0f} rpm (f_m {summary['mesh_frequency_Hz']:.1f} Hz): "
            f"a at f_m, 2 f_m, 3 f_m = {h[0]:.3g}, {h[1]:.3g}, {h[2]:.3g} m/s2; hysteresis loop "
            f"{summary['hysteresis']['loop_area_J']:.3g} J; {summary['wall_s']:.1f} s"
        )
    elif args.study in ("rms-map",) + SWEEP_STUDIES:
        print(_sweep_line(args.study, case, summary))
    elif args.study == "stiffness":
        print(
            f"mesh stiffness ({summary['source']}, {summary['direction']}): mean {summary['mean_N_per_m']:.4g} N/m,"
            f" peak-to-peak {summary['peak_to_peak_N_per_m']:.4g} N/m"
        )
    elif args.study == "backlash":
        print(
            f"backlash study {case.name}: masses x {summary['mass_scale']:.3f}, mesh mode at "
            f"{summary['mesh_mode_rpm']:.0f} rpm; run-up peak (rpm, amplitude um), Model A / Model B:"
        )
        for k, b in enumerate(summary["half_backlash_um"]):
            a, m = summary["models"]["A"][k], summary["models"]["B"][k]
            print(
                f"  b = {b:g} um: {a['peak_speed_rpm']:.0f} rpm {a['peak_amplitude']:.2f} / "
                f"{m['peak_speed_rpm']:.0f} rpm {m['peak_amplitude']:.2f}"
            )
    else:
        loss = summary["contact_loss_band_rpm"]
        loss_text = (
            "no contact loss at the peak" if loss is None else f"contact lost {loss[0]:.0f} to {loss[1]:.0f} rpm"
        )
        print(
            f"run-{summary['sweep_direction']} {case.name}: peak {summary['peak_amplitude']:.3f} um "
            f"({summary['amplitude_quantity']}) at {summary['peak_speed_rpm']:.0f} rpm, -3 dB band "
            f"{summary['band_rpm'][0]:.0f} to {summary['band_rpm'][1]:.0f} rpm, {loss_text}, "
            f"{summary['contact_loss_events']} gap-edge crossings, {summary['wall_s']:.1f} s"
        )
    for f in summary.get("figures", []):
        print(f"  {f}")
    return 0


def _rms_map(args, case) -> dict:
    from nlrom.lumped.rms_map import rms_map

    torques = args.torques_nm if args.torques_nm is not None else None if args.torque is None else (args.torque,)
    result = rms_map(case, args.speeds_rpm, torques, workers=args.workers)
    return result.summary()


def _spectrum(args, case) -> dict:
    from nlrom.lumped.model import helical_pair_model
    from nlrom.lumped.spectrum import steady_spectrum

    speed = args.speed_rpm * RPM if args.speed_rpm is not None else case.manoeuvre.speed_end
    if not speed > 0:
        raise NlromInputError(
            f"{case.path}: [manoeuvre] speed_end_rpm = {speed / RPM:g}: allowed: > 0 for the "
            "spectrum, or give --speed-rpm"
        )
    half_backlash = None if args.half_backlash_um is None else args.half_backlash_um * 1e-6
    model = helical_pair_model(case, torque=args.torque, half_backlash=half_backlash)
    summary, _ = steady_spectrum(model, speed)
    return summary


def _nonlinear_sweep(args, case) -> dict:
    from nlrom.lumped import nonlinear

    omegas = args.omega if args.omega is not None else OMEGA_GRID(DEFAULT_OMEGA[args.study])
    if args.model == "torsional":
        system = nonlinear.torsional_system_from_case(case, torque=args.torque)
    else:
        from nlrom.lumped.model import helical_pair_model

        half_backlash = None if args.half_backlash_um is None else args.half_backlash_um * 1e-6
        system = nonlinear.PairSystem.of(
            helical_pair_model(case, torque=args.torque, half_backlash=half_backlash), omega_max=float(omegas.max())
        )
    kw = {}
    if args.transient_periods is not None:
        kw["transient_periods"] = args.transient_periods
    if args.sample_periods is not None:
        kw["sample_periods"] = args.sample_periods
    if args.study == "bifurcation":
        out = nonlinear.bifurcation(system, omegas, workers=args.workers, **kw)
    elif args.study == "lyapunov":
        out = nonlinear.lyapunov_sweep(system, omegas, intervals=args.intervals, workers=args.workers, **kw)
    else:
        out = nonlinear.amplitude_cloud(system, omegas, args.fluctuation, workers=args.workers, **kw)
    out["model"] = args.model
    out["parameters"] = _system_parameters(system)
    return plain(out)


def _system_parameters(system) -> dict:
    from nlrom.lumped.nonlinear import ClearanceSystem

    if isinstance(system, ClearanceSystem):
        return {
            "zeta": system.zeta,
            "mean_load_ratio": system.mean_force,
            "stiffness_fluctuation": system.stiffness_modulation,
            "static_error_amplitude_ratio": system.error_amplitude,
            "steps_per_period": system.steps_per_period,
        }
    return {
        "reference_frequency_Hz": system.reference_frequency,
        "steps_per_period": system.steps_per_period,
        "torque_Nm": system.model.pinion_torque,
        "half_backlash_um": system.model.half_backlash * 1e6,
    }


def _sweep_line(study, case, summary) -> str:
    if study == "rms-map":
        peaks = ", ".join(f"{t} N m: {s:.0f} rpm" for t, s in summary["peak_speed_rpm"].items())
        return (
            f"rms-map {case.name} ({summary['excitation']}): {len(summary['speeds_rpm'])} speeds, peak {peaks}; "
            f"{summary['wall_s']:.1f} s"
        )
    omegas = summary["omega"]
    text = f"{study} {case.name} ({summary['model']}): Omega_h {omegas[0]:g} to {omegas[-1]:g}, {len(omegas)} points"
    if study == "lyapunov":
        positive = sum(1 for v in summary["largest_exponent"] if v > 0)
        text += f", {positive} with a positive exponent"
    elif study == "bifurcation":
        text += f", {sum(1 for d in summary['distinct_points'] if d == 1)} period-1"
    return text + f"; {summary['wall_s']:.1f} s"


def _write_figures(study, case, result, folder: Path) -> list[str]:
    from nlrom.lumped import figures as lumped_figures

    if study == "stiffness":
        jobs = [(f"{case.name}_{study}.png", lambda path: lumped_figures.stiffness_figure(case, path))]
    elif study == "runup":
        jobs = [
            (f"{case.name}_runup.png", lambda path: lumped_figures.runup_figure(result, path)),
            (f"{case.name}_runup_spectrogram.png", lambda path: lumped_figures.runup_spectrogram_figure(result, path)),
        ]
    else:
        draw = getattr(lumped_figures, study.replace("-", "_") + "_figure")
        jobs = [(f"{case.name}_{study}.png", lambda path: draw(result, path))]
    folder.mkdir(parents=True, exist_ok=True)
    for name, job in jobs:
        job(folder / name)  # each figure is written atomically (nlrom.post.figures.save_figure)
    return [str(folder / name) for name, _ in jobs]
