"""Static loaded tooth contact: flank compliance, local contact law, LTCA, mesh stiffness.

``contact_setup`` builds the FE bodies' flank compliance tables, ``ltca.ltca`` solves the unilateral
contact of one flank over the mesh cycle, ``mesh_stiffness_study`` runs both flanks at the
case's torques with the pitch-point compliance breakdown (docs/contact.md)."""

from nlrom.contact.breakdown import PitchBreakdown, body_pitch_compliance, pitch_breakdown
from nlrom.contact.compliance import contact_weight_vectors, flank_compliance
from nlrom.contact.local import LocalLaw, local_approach
from nlrom.contact.ltca import (
    ContactSetup,
    FlankLTCA,
    MeshStiffnessStudy,
    contact_setup,
    mesh_stiffness_study,
    solve_unilateral,
)

__all__ = [
    "ContactSetup",
    "FlankLTCA",
    "LocalLaw",
    "MeshStiffnessStudy",
    "PitchBreakdown",
    "body_pitch_compliance",
    "contact_setup",
    "contact_weight_vectors",
    "flank_compliance",
    "local_approach",
    "mesh_stiffness_study",
    "pitch_breakdown",
    "solve_unilateral",
]
