"""Lumped-parameter helical gear models (6-DOF bending-torsion-axial pair with backlash) and
their analyses: run-ups, RMS maps, bifurcation and Poincare sections, Lyapunov exponents,
spectra, the studies of seeds 000-003 and their figures."""
