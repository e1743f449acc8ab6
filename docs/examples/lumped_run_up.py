"""A lumped 6-DOF helical pair from Python: [Backside-6DOF]'s run-up 0 -> 10000 rpm of
cases/helical_backside.toml, its envelope and the natural frequencies it passes.

    python docs/examples/lumped_run_up.py      # a few seconds
"""

from pathlib import Path

import nlrom
from nlrom.lumped.model import helical_pair_model

CASES = Path(__file__).resolve().parents[2] / "cases"


def main() -> dict:
    case = nlrom.load_case(CASES / "helical_backside.toml")
    model = helical_pair_model(case)
    print("natural frequencies (Hz):", ", ".join(f"{f:.0f}" for f in model.natural_frequencies()))
    runup = nlrom.run_up(case, model=model)
    summary = runup.summary()
    print(
        f"peak {summary['peak_amplitude']:.3f} um ({summary['amplitude_quantity']}) at "
        f"{summary['peak_speed_rpm']:.0f} rpm, -3 dB band {summary['band_rpm'][0]:.0f} to {summary['band_rpm'][1]:.0f} rpm"
    )
    return {"model": model, "summary": summary}


if __name__ == "__main__":
    main()
