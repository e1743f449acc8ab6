"""The plane model of the 2D bodies: plane stress, plane strain, or the generalised model.

A spur tooth loaded uniformly across its face width b is in plane strain (eps_zz = 0) in the
interior of the face, where the neighbouring material holds it, and free of axial stress at its
two end faces. The axial stress nu (sigma_xx + sigma_yy) of the interior relaxes to zero at an
end face over a Saint-Venant decay length of the order of the section's thickness. Taking that
length as half the tooth's root chord S_f = 2 r_f sin(theta_f) at each end face (the section
that carries the bending), the fraction of the face in plane strain is

    psi = max(0, 1 - S_f / b),

and the generalised plane model gives the toothed rim (teeth and rim, whose axial extent is
the face) the elasticity D = (1 - psi) D_plane_stress + psi D_plane_strain
(:func:`nlrom.fe.material.generalised_plane_elasticity`). Web and hub stay plane stress: they
carry the torque as in-plane shear, whose modulus G is the same in both plane models. The
rule is derived, not fitted; docs/contact.md holds it against the 3D tet10 FE of the same bodies
(b/m = 3, 5, 10), and ``plane_model = "stress"`` or ``"strain"`` gives the two bounds.
"""

from __future__ import annotations

import math

import numpy as np

#: allowed values of ``[mesh] plane_model``
PLANE_MODELS = ("generalised", "stress", "strain")


def root_chord(gear) -> float:
    """S_f = 2 r_f sin(theta_f): the tooth's chord on the root circle (theta_f the half angle of
    the rack-generated tooth there, :func:`nlrom.geometry.gear.tooth_profile`)."""
    from nlrom.geometry.gear import tooth_profile

    return 2.0 * gear.root_radius * math.sin(tooth_profile(gear).root_angle)


def plane_strain_fraction(plane_model: str, face_width: float, root_chord_length: float) -> float:
    """psi of the toothed rim for ``plane_model`` (module docstring): 0 for plane stress, 1 for
    plane strain, max(0, 1 - S_f / b) for the generalised model."""
    if plane_model == "stress":
        return 0.0
    if plane_model == "strain":
        return 1.0
    if plane_model == "generalised":
        return max(0.0, 1.0 - root_chord_length / face_width)
    raise ValueError(f"plane_model = {plane_model!r}: allowed: {', '.join(PLANE_MODELS)}")


def element_strain_fractions(mesh, plane_model: str, face_width: float, gear) -> np.ndarray:
    """psi per element of a 2D body mesh: the rule's value in the toothed rim, 0 elsewhere."""
    from nlrom.io.mesh import REGIONS

    psi = plane_strain_fraction(plane_model, face_width, root_chord(gear))
    return np.where(mesh.element_region == REGIONS["rim"], psi, 0.0)
