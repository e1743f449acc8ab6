"""Gear geometry: rack-generated involute profiles and pair kinematics."""

from nlrom.geometry.gear import GearGeometry, GeometryError, ToothProfile, build_gear_geometry, tooth_profile
from nlrom.geometry.pair import ContactPoint, PairGeometry, geometry_summary, pair_geometry

__all__ = [
    "GearGeometry",
    "GeometryError",
    "ToothProfile",
    "build_gear_geometry",
    "tooth_profile",
    "ContactPoint",
    "PairGeometry",
    "geometry_summary",
    "pair_geometry",
]
