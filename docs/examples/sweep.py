"""A sweep on Dask from Python: [Backside-6DOF]'s run-up of cases/helical_backside.toml at two pinion
torques, as the `lumped-runup` study of `nlrom sweep` (docs/sweeps.md), and its catalogue.

    python docs/examples/sweep.py [OUTPUT_DIR]      # under a minute (a LocalCluster of 2 workers)
"""

import sys
from pathlib import Path

import nlrom

CASES = Path(__file__).resolve().parents[2] / "cases"

SWEEP = f"""
[sweep]
base = "{(CASES / "helical_backside.toml").as_posix()}"
study = "lumped-runup"
name = "example_torque"

[parameters]
torque_Nm = [200.0, 800.0]
"""


def main(folder: Path):
    spec = nlrom.parse_sweep(SWEEP, str(folder / "example_torque.toml"))
    outcome = nlrom.run_sweep(
        spec,
        output=folder / "example_torque",
        workers=2,
        progress=False,
        dashboard_address=None,
        cache_dir=folder / "meshes",
    )
    for row in outcome.rows:  # the catalogue's rows: inputs and headline results of each point
        print(
            f"{row['torque_Nm']:g} N m: {row['status']}, run-up peak "
            f"{row['peak_amplitude_um']:.2f} um at {row['peak_speed_rpm']:.0f} rpm"
        )
    print("catalogue:", ", ".join(str(p) for p in outcome.catalogue))
    return outcome


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "example_output"))
