"""NL-ROM dynamics: numba Newmark stepper with contact loss and vibro-impacts, manoeuvres, results.

``simulate`` runs a case's manoeuvre on its ROM into an HDF5 result (checkpoints, resume);
``stepper_operators`` builds the modal operators of the run's boundary conditions;
``run_campbell`` gives the Campbell diagram of the coupled ROM (docs/dynamics.md)."""

from nlrom import lazy_exports

_PUBLIC = {
    "Manoeuvre": "nlrom.dynamics.run",
    "RunDiverged": "nlrom.dynamics.run",
    "simulate": "nlrom.dynamics.run",
    "manoeuvre_from_case": "nlrom.dynamics.run",
    "run_campbell": "nlrom.dynamics.run",
    "StepperOperators": "nlrom.dynamics.operators",
    "stepper_operators": "nlrom.dynamics.operators",
    "slot_profile_gaps": "nlrom.dynamics.operators",
    "mesh_mode_frequencies": "nlrom.dynamics.operators",
    "campbell_diagram": "nlrom.dynamics.campbell",
}
__all__ = sorted(_PUBLIC)
__getattr__ = lazy_exports(__name__, _PUBLIC)
