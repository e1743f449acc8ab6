"""Mesh-stiffness sources between the geometry and the contact analysis: the Fourier-series type
(:mod:`nlrom.stiffness.series`), ISO 6336-1 method B with the GVSB shape
(:mod:`nlrom.stiffness.iso6336`) and the potential energy method (:mod:`nlrom.stiffness.pem`)."""

from nlrom.stiffness.iso6336 import iso6336_gvsb_stiffness, iso6336_mesh_stiffness
from nlrom.stiffness.pem import pem_mesh_stiffness, pem_stiffness
from nlrom.stiffness.series import MeshStiffness, from_samples, from_sine_series, reversed_and_shifted

__all__ = [
    "MeshStiffness",
    "from_samples",
    "from_sine_series",
    "iso6336_gvsb_stiffness",
    "iso6336_mesh_stiffness",
    "pem_mesh_stiffness",
    "pem_stiffness",
    "reversed_and_shifted",
]
