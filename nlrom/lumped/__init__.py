"""Lumped-parameter helical gear models (6-DOF bending-torsion-axial pair with backlash)."""
