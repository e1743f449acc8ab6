"""Lumped-parameter helical gear models (6-DOF bending-torsion-axial pair with backlash) and
their analyses: run-ups, RMS maps, bifurcation and Poincare sections, Lyapunov exponents,
spectra, the studies of [Backside-6DOF], [Du2020], [Brake-PEM] and [Friction-5DOF] and their figures.

``helical_pair_model`` composes the pair of a case (stiffness -> base model -> friction and
STE -> excitation with the mesh-in impact); ``simulate`` and ``run_up`` integrate it."""

from nlrom import lazy_exports

_PUBLIC = {
    "HelicalPairModel": "nlrom.lumped.model",
    "LumpedResult": "nlrom.lumped.model",
    "helical_pair_model": "nlrom.lumped.model",
    "simulate": "nlrom.lumped.model",
    "run_up": "nlrom.lumped.runup",
    "mesh_stiffness_from_case": "nlrom.lumped.stiffness",
    "backlash_study": "nlrom.lumped.studies",
    "stiffness_summary": "nlrom.lumped.studies",
    "steady_spectrum": "nlrom.lumped.spectrum",
    "bifurcation": "nlrom.lumped.nonlinear",
    "lyapunov_sweep": "nlrom.lumped.nonlinear",
    "amplitude_cloud": "nlrom.lumped.nonlinear",
    "largest_lyapunov_exponent": "nlrom.lumped.lyapunov",
    "integrate_clearance": "nlrom.lumped.clearance",
    "ClearanceHarmonicBalance": "nlrom.lumped.harmonic_balance",
}
__all__ = sorted(_PUBLIC)
__getattr__ = lazy_exports(__name__, _PUBLIC)
