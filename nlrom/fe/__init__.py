"""Finite elements: element kernels, assembly, central node, modal analysis."""

from nlrom.fe.assembly import assemble_stiffness_and_mass
from nlrom.fe.central_node import CentralNodeModel, reduce_to_central_node
from nlrom.fe.elements import ELEMENT_TYPES, TET10, TRI6, get_element_type
from nlrom.fe.material import IsotropicMaterial
from nlrom.fe.modal import ModalResult, modal_analysis, modal_assurance_criterion, polar_moment_of_inertia, total_mass
from nlrom.fe.rigid_body import rigid_body_modes

__all__ = [
    "CentralNodeModel",
    "ELEMENT_TYPES",
    "IsotropicMaterial",
    "ModalResult",
    "TET10",
    "TRI6",
    "assemble_stiffness_and_mass",
    "get_element_type",
    "modal_analysis",
    "modal_assurance_criterion",
    "polar_moment_of_inertia",
    "reduce_to_central_node",
    "rigid_body_modes",
    "total_mass",
]
