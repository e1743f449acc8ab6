"""Flank compliance of the 3D (tet10) bodies at one roll distance, resolved across the face.

The check of the 2D plane model (:mod:`nlrom.fe.plane_model`) against the bodies it stands
for: the same sector mesh extruded across the face (:func:`nlrom.mesh.body.body_mesh_3d`),
loaded on the flank at the pitch point by unit strip loads that cover the profile strip of
half-width c (as in 2D) times one face strip [z_0, z_1]. The face strips are the union of both
bodies' axial element layers within the face; a load's nodal weights are the profile weights
of :func:`nlrom.contact.compliance.strip_weights` times the integrals of the quadratic axial
shape functions over [z_0, z_1] (:func:`nlrom.contact.compliance.quadratic_integrals`), and
the same weights measure the mean normal displacement, so the face compliance matrix is
symmetric. A single pair at the pitch point is then the
unilateral problem of the LTCA over the face strips (one rigid approach, loads free to
distribute across the face, the local contact law per strip).

Spur pairs only (a helical contact line crosses the profile); the hub is held.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nlrom.case import Case, NlromInputError
from nlrom.contact.compliance import load_direction, quadratic_integrals, strip_weights
from nlrom.contact.local import LocalLaw
from nlrom.fe.body_model import body_model
from nlrom.fe.solver import DirectSolver
from nlrom.geometry.pair import pair_geometry


@dataclass(frozen=True)
class FaceCompliance:
    """Compliance between face strips of one body at one roll distance (m/N)."""

    body: str
    strips: np.ndarray  #: (S + 1,) strip edges across the face (m)
    matrix: np.ndarray  #: (S, S) mean normal displacement of strip j under a unit load on strip i
    dofs: int
    solver: str


def face_compliance(
    model, gear, flank: str, roll: float, strip_half_width: float, strips: np.ndarray, solver: str = "auto"
) -> FaceCompliance:
    """Face compliance matrix of a hub-fixed 3D body at roll distance ``roll`` (module docstring)."""
    mesh, central = model.mesh, model.central
    ids = mesh.node_groups[f"{flank}_flank"][0]
    z = np.round(mesh.nodes[ids, 2], 12)
    levels = np.unique(z)
    radius = np.hypot(*mesh.nodes[ids, :2].T)
    arc = (radius**2 - gear.base_radius**2) / (2.0 * gear.base_radius)
    direction = load_direction(gear, flank, roll, 0)
    vectors = np.zeros((3 * len(mesh.nodes), len(strips) - 1))
    for level_index, level in enumerate(levels):
        on_level = np.flatnonzero(z == level)
        order = on_level[np.argsort(arc[on_level])]
        profile = strip_weights(arc[order], roll**2 / (2.0 * gear.base_radius), strip_half_width)
        for s in range(len(strips) - 1):
            axial = quadratic_integrals(levels, strips[s], strips[s + 1])[level_index]
            if axial:
                for c in range(2):
                    vectors[3 * ids[order] + c, s] += axial * profile * direction[c]
    vectors /= np.diff(strips)  # the axial weights of a strip sum to its width: a unit force each
    factor = DirectSolver(central.stiffness, solver, positive_definite=model.hub == "fixed")  # SPD with the hub held
    displacement = central.transformation @ factor.solve(central.transformation.T @ vectors)
    matrix = vectors.T @ displacement
    return FaceCompliance(
        body=mesh.name,
        strips=strips,
        matrix=0.5 * (matrix + matrix.T),
        dofs=central.stiffness.shape[0],
        solver=factor.method,
    )


def _rim_levels(case: Case, name: str) -> np.ndarray:
    from nlrom.mesh.body import axial_levels, region_extents

    spec = case.gears()[name]
    levels = axial_levels(list(region_extents(spec).values()), case.mesh.axial_element_size)
    half = spec.face_width / 2
    return levels[(levels >= -half - 1e-12) & (levels <= half + 1e-12)]


def single_pair_stiffness_3d(
    case: Case, torque: float, flank: str = "drive", mesh_dir: Path | str = "meshes", solver: str = "auto"
) -> dict:
    """The pitch-point pair of the 3D bodies: single-pair stiffness between F/2 and F,
    F = T / r_b1 (the 2D breakdown's definition), and the load distribution across the face."""
    pair = pair_geometry(case)
    if pair.pinion.helix_angle != 0.0:
        raise NlromInputError(
            f"{case.path}: [pinion] helix_angle_deg: the 3D face compliance check takes spur pairs; allowed: 0"
        )
    strip = case.contact.load_strip_half_width or 0.3 * pair.pinion.normal_module
    length = pair.line_of_action_length
    roll = {"pinion": pair.pitch_point_roll, "gear": length - pair.pitch_point_roll}
    strips = np.unique(np.round(np.concatenate([_rim_levels(case, b) for b in roll]), 12))
    compliance = {}
    for name, gear in (("pinion", pair.pinion), ("gear", pair.gear)):
        model = body_model(case, name, "fixed", dim=3, mesh_dir=mesh_dir)
        compliance[name] = face_compliance(model, gear, flank, roll[name], strip, strips, solver)
    matrix = compliance["pinion"].matrix + compliance["gear"].matrix
    law = LocalLaw(strip, case.material.youngs_modulus, case.material.poisson_ratio)
    widths = np.diff(strips)
    reduced_radius = np.full(len(widths), roll["pinion"] * roll["gear"] / length)
    load = torque / pair.pinion.base_radius

    def approach(force):
        from nlrom.contact.ltca import solve_unilateral

        loads, value, _ = solve_unilateral(
            matrix, np.zeros(len(widths)), reduced_radius, widths, force, law, np.ones(len(widths))
        )
        return value, loads

    full, loads = approach(load)
    half, _ = approach(0.5 * load)
    return {
        "single_pair_stiffness_N_per_m": 0.5 * load / (full - half),
        "load_N": load,
        "strips_m": strips.tolist(),
        "load_per_width_N_per_m": (loads / widths).tolist(),
        "dofs": {b: c.dofs for b, c in compliance.items()},
        "solver": compliance["pinion"].solver,
    }
