"""The NL-ROM chain from Python on the demo pair: geometry, loaded tooth contact, Craig-Bampton
NL-ROM at 8 mesh positions, a short speed-up with the torque-driven pinion, its DTE report.

    python docs/examples/nlrom_speed_up.py [OUTPUT_DIR]      # about a minute (meshes and ROM cached)
"""

import math
import sys
from importlib.resources import files
from pathlib import Path

import nlrom


def main(folder: Path) -> dict:
    case = nlrom.load_case(files("nlrom") / "data" / "demo.toml")
    pair = nlrom.pair_geometry(case)
    print(
        f"{case.name}: {pair.pinion.teeth}/{pair.gear.teeth} teeth, contact ratio {pair.transverse_contact_ratio:.3f}"
    )

    study = nlrom.mesh_stiffness_study(case, torques=[20.0], positions=8)  # drive and coast LTCA
    drive = study.summary()[0]["drive"]
    print(f"mesh stiffness at 20 N m: mean {drive['mean_N_per_m']:.4g} N/m, STE {drive['ste_mean_um']:.3f} um")

    case = case.with_values({"contact.torques_Nm": [20.0]})
    rom, cached = nlrom.reduced_model(case, positions=8, mesh_dir=folder / "meshes")
    print(f"ROM: {rom.coupled_dofs} coupled DoFs at {len(rom.positions)} positions ({'cached' if cached else 'built'})")

    rpm = lambda n: n * math.pi / 30
    manoeuvre = nlrom.Manoeuvre(rpm(2500), rpm(3500), 0.05)
    path = nlrom.simulate(case, rom, 20.0, folder / "speed_up_20Nm.h5", manoeuvre, progress=False)
    result = nlrom.report(path)
    print(f"peak mean DTE {result.mean_dte_um.max():.3f} um, contact loss steps {result.contact_loss_steps}")
    dte = nlrom.open_result(path).read("dte_m")  # the file's records (or .to_xarray() with xarray installed)
    print(f"{len(dte)} DTE records, {dte.min() * 1e6:.3f} to {dte.max() * 1e6:.3f} um")
    return {
        "mean_stiffness_N_per_m": drive["mean_N_per_m"],
        "ste_mean_um": drive["ste_mean_um"],
        "report": result,
        "rom": rom,
    }


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "example_output"))
