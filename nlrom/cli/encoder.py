"""``nlrom encoder FILE.csv``: measured DTE from two encoder records ([Backside-6DOF] test procedure).

Base radii and the pinion tooth count come from ``--case`` or from
``--pinion-base-radius-mm``, ``--gear-base-radius-mm``, ``--pinion-teeth``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from nlrom.cli.common import JSON, PNG, bounded, print_json


def register(verbs) -> None:
    p = verbs.add_parser(
        "encoder",
        parents=[PNG, JSON],
        help="measured DTE, its dynamic part, acceleration and figures from two encoder angle records (CSV)",
    )
    p.add_argument("csv", help="CSV with header time_s, pinion_angle_rad|deg, gear_angle_rad|deg")
    p.add_argument("--case", default=None, help="case file giving the base radii and the pinion teeth")
    for body in ("pinion", "gear"):
        p.add_argument(
            f"--{body}-base-radius-mm",
            type=bounded(float, 0.0, low_open=True, unit="mm"),
            default=None,
            help=f"{body} base radius (default: from --case)",
        )
    p.add_argument("--pinion-teeth", type=bounded(int, 5, 2000), default=None, help="for the orders (mesh order = z_p)")
    p.add_argument(
        "--highpass-hz",
        type=bounded(float, 0.0, low_open=True, unit="Hz"),
        default=100.0,
        help="high-pass cutoff of the dynamic DTE (100)",
    )
    p.add_argument(
        "--lowpass-hz",
        type=bounded(float, 0.0, low_open=True, unit="Hz"),
        default=None,
        help="low-pass before differentiation (none)",
    )
    p.add_argument(
        "--overlay",
        default=None,
        metavar="JSON",
        help="simulated run-up to overlay (the --json output of nlrom lumped --study runup)",
    )
    p.set_defaults(run=run_encoder)


def _radii(args):
    from nlrom.case import load_case
    from nlrom.errors import NlromInputError

    rp = None if args.pinion_base_radius_mm is None else args.pinion_base_radius_mm * 1e-3
    rg = None if args.gear_base_radius_mm is None else args.gear_base_radius_mm * 1e-3
    teeth = args.pinion_teeth
    if args.case:
        from nlrom.geometry import pair_geometry

        case = load_case(args.case)
        pair = pair_geometry(case)
        rp = rp or pair.pinion.base_radius
        rg = rg or pair.gear.base_radius
        teeth = teeth or case.pinion.teeth
    if rp is None or rg is None:
        raise NlromInputError("base radii: give --case or both --pinion-base-radius-mm and --gear-base-radius-mm")
    return rp, rg, teeth


def run_encoder(args) -> int:
    from nlrom.errors import NlromInputError
    from nlrom.post.encoder import analyse_encoders, encoder_figures, read_encoder_csv

    rp, rg, teeth = _radii(args)
    overlay = None
    if args.overlay:
        try:
            overlay = json.loads(Path(args.overlay).read_text())
        except (OSError, ValueError) as err:
            raise NlromInputError(f"--overlay {args.overlay}: not a readable JSON file: {err}") from None
        if not isinstance(overlay, dict) or "speeds_rpm" not in overlay:
            raise NlromInputError(f"--overlay {args.overlay}: needs 'speeds_rpm' (nlrom lumped --study runup --json)")
    if args.lowpass_hz is not None and not args.lowpass_hz > args.highpass_hz:
        raise NlromInputError(f"--lowpass-hz {args.lowpass_hz:g}: allowed: above --highpass-hz {args.highpass_hz:g}")
    record = read_encoder_csv(args.csv)
    analysis = analyse_encoders(record, rp, rg, teeth, highpass_hz=args.highpass_hz, lowpass_hz=args.lowpass_hz)
    summary = analysis.summary()
    if args.png:
        folder = Path(args.png)
        folder.mkdir(parents=True, exist_ok=True)
        pairs = encoder_figures(analysis, folder / Path(args.csv).stem, overlay)
        for temporary, target in pairs:
            os.replace(temporary, target)
        summary["figures"] = [target for _, target in pairs]
    if args.json:
        print_json(summary)
        return 0
    print(
        f"encoder {Path(args.csv).name}: {summary['samples']} samples at {summary['sample_rate_Hz']:.0f} Hz, "
        f"{summary['speed_range_rpm'][0]:.0f} to {summary['speed_range_rpm'][1]:.0f} rpm; dynamic DTE RMS "
        f"{summary['dte_dynamic_rms_um']:.3f} um, dominant {summary['dominant_amplitude_um']:.3f} um at "
        f"{summary['dominant_frequency_Hz']:.1f} Hz"
        + (f" (order {summary['dominant_order']:.2f}, mesh order {teeth})" if "dominant_order" in summary else "")
    )
    for f in summary.get("figures", []):
        print(f"  {f}")
    return 0
