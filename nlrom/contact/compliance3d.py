"""Flank compliance of a 3D (tet10) body on a grid of profile stations times face strips.

The 3D counterpart of :mod:`nlrom.contact.compliance`. A contact load on the flank acts as a
uniform pressure over the profile strip of half-width c (as in 2D) times one face strip
[z_0, z_1]; its nodal forces are the profile weights of
:func:`nlrom.contact.compliance.strip_weights` at each axial node level times the integrals of
the quadratic axial shape functions over [z_0, z_1]
(:func:`nlrom.contact.compliance.quadratic_integrals`) divided by the strip width (a unit
force), in the direction of the transverse line of action. The same weights measure the mean
normal displacement, so the table is symmetric (Maxwell-Betti). The face strips are the union
of both bodies' axial element layers within the face, each split in two (:func:`face_strips`).

Unit loads on tooth 0 at M roll stations x S strips: one factorisation (Pardiso's Cholesky
with the hub held, :class:`nlrom.fe.solver.DirectSolver`) and M S solves per body and flank;
the response is measured at the same grid on teeth -D..D, which by cyclic symmetry gives the
compliance of any pair of teeth. Between stations the cubic interpolating (not-a-knot) spline
along the profile, exact at the stations; across the face the strips are the LTCA's unknowns.

Spur pairs only: a helical contact line crosses the profile and its load has an axial
component, which this table does not hold yet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import make_interp_spline

from nlrom.contact.compliance import load_direction, quadratic_integrals, station_grid, strip_weights, tooth_offset
from nlrom.fe.rigid_body import axial_rotation_field
from nlrom.fe.solver import DirectSolver

#: right-hand sides solved at once (bounds the dense displacement block in memory)
SOLVE_CHUNK = 64


def strip_index(edges: np.ndarray, axial) -> np.ndarray:
    """Index of the face strip (edges ``edges``) holding each axial position."""
    return np.clip(np.searchsorted(edges, axial) - 1, 0, len(edges) - 2)


@dataclass(frozen=True)
class FaceFlankCompliance:
    """Compliance table of one 3D body's drive or coast flanks (m/N).

    ``table[k, a, s, b, t]``: mean normal displacement at station b, strip t of tooth
    ``offsets[k]`` under a unit load at station a, strip s of tooth 0."""

    body: str
    flank: str
    stations: np.ndarray  #: (M,) roll distances of the stations
    strips: np.ndarray  #: (S + 1,) strip edges across the face (m)
    offsets: np.ndarray  #: (K,) tooth offsets -D..D
    table: np.ndarray  #: (K, M, S, M, S)
    moment_arm: np.ndarray  #: (M, S) a = |w^T r|: lever arm of each unit load about the axis
    strip_half_width: float
    dofs: int
    solver: str

    def __post_init__(self):
        object.__setattr__(self, "_weights", make_interp_spline(self.stations, np.eye(len(self.stations)), k=3))

    def strip_of(self, axial) -> np.ndarray:
        """Index of the face strip holding each axial position."""
        return strip_index(self.strips, axial)

    def point_arm(self, roll, axial) -> np.ndarray:
        """Lever arm of a contact load at roll distance ``roll`` on the strip at ``axial``."""
        strip = self.strip_of(axial)
        return np.array(
            [np.interp(r, self.stations, self.moment_arm[:, s]) for r, s in zip(np.atleast_1d(roll), strip)]
        )

    def point_matrix(self, tooth, roll, axial, teeth: int) -> np.ndarray:
        """C[i, j]: displacement at contact point i under a unit load at point j, points given by
        their tooth, roll distance and axial position (interpolated along the profile)."""
        tooth, roll = np.asarray(tooth), np.asarray(roll, dtype=float)
        strip, weight = self.strip_of(axial), self._weights(roll)
        out = np.zeros((len(tooth), len(tooth)))
        for loaded in np.unique(tooth):
            cols = np.flatnonzero(tooth == loaded)
            for measured in np.unique(tooth):
                rows = np.flatnonzero(tooth == measured)
                k = tooth_offset(int(loaded), int(measured), teeth) - int(self.offsets[0])
                if not 0 <= k < len(self.offsets):
                    continue
                block = self.table[k][:, strip[cols]][:, :, :, strip[rows]]  # (M, J, M, I)
                out[np.ix_(rows, cols)] = np.einsum("ja,ajbi,ib->ij", weight[cols], block, weight[rows])
        return out


#: face strips per axial element layer: the quadratic layer resolves a load that varies
#: linearly across it, which two strips of constant load per width sample
STRIPS_PER_LAYER = 2


def face_strips(case, per_layer: int = STRIPS_PER_LAYER) -> np.ndarray:
    """Strip edges across the face: the union of both bodies' axial element levels within it,
    each interval split into ``per_layer`` equal strips."""
    from nlrom.mesh.body import axial_levels, region_intervals

    levels = []
    for spec in case.gears().values():
        corner = axial_levels(list(region_intervals(spec).values()), case.mesh.axial_element_size)
        half = spec.face_width / 2
        levels.append(corner[(corner >= -half - 1e-12) & (corner <= half + 1e-12)])
    edges = np.unique(np.round(np.concatenate(levels), 12))
    fractions = np.arange(per_layer) / per_layer
    return np.append((edges[:-1, None] + fractions * np.diff(edges)[:, None]).ravel(), edges[-1])


def face_weight_vectors(mesh, gear, flank: str, roll, tooth: int, strip_half_width: float, strips) -> sp.csc_matrix:
    """(3 n_nodes, M S) sparse vectors: the nodal forces of a unit contact load at each roll
    distance (M) and face strip (S) on ``tooth``'s ``flank`` flank (column a S + s), and the
    weights of its mean normal displacement (module docstring)."""
    roll = np.atleast_1d(np.asarray(roll, dtype=float))
    tooth_zero = mesh.node_groups[f"{flank}_flank"][0]
    ids = mesh.node_groups[f"{flank}_flank"][tooth % mesh.teeth]
    z = np.round(mesh.nodes[tooth_zero, 2], 12)
    levels = np.unique(z)
    arc = (np.hypot(*mesh.nodes[tooth_zero, :2].T) ** 2 - gear.base_radius**2) / (2.0 * gear.base_radius)
    direction = load_direction(gear, flank, roll, tooth)  # (M, 2)
    count = len(strips) - 1
    axial_weights = np.column_stack(  # (levels, S): a unit load per strip
        [quadratic_integrals(levels, lo, hi) / (hi - lo) for lo, hi in zip(strips[:-1], strips[1:])]
    )
    rows, cols, values = [], [], []
    for level_index, level in enumerate(levels):
        on_level = np.flatnonzero(z == level)
        order = on_level[np.argsort(arc[on_level])]
        profile = np.array(
            [strip_weights(arc[order], r * r / (2.0 * gear.base_radius), strip_half_width) for r in roll]
        )
        for s in range(count):
            axial = axial_weights[level_index, s]
            if not axial:
                continue
            for a in range(len(roll)):
                for c in range(2):
                    rows.append(3 * ids[order] + c)
                    cols.append(np.full(len(order), a * count + s))
                    values.append(axial * profile[a] * direction[a, c])
    rows, cols, values = np.concatenate(rows), np.concatenate(cols), np.concatenate(values)
    return sp.csc_matrix((values, (rows, cols)), shape=(3 * len(mesh.nodes), len(roll) * count))


def face_flank_compliance(
    model,
    gear,
    flank: str,
    roll_range: tuple[float, float],
    strip_half_width: float,
    strips: np.ndarray,
    stations: int = 24,
    max_offset: int = 3,
    factor: DirectSolver | None = None,
    include: float | None = None,
) -> FaceFlankCompliance:
    """Tabulate the compliance of ``flank`` flanks of a hub-fixed 3D body (module docstring).

    ``factor``: a factorisation of the body's central-node stiffness to reuse;
    ``include``: a roll distance the stations must hold (:func:`station_grid`)."""
    mesh, central = model.mesh, model.central
    if mesh.dim != 3:
        raise ValueError("the face compliance is tabulated on 3D bodies")
    roll = station_grid(roll_range, stations, include)
    count = len(strips) - 1
    offsets = np.arange(-max_offset, max_offset + 1)
    measures = [face_weight_vectors(mesh, gear, flank, roll, int(k), strip_half_width, strips) for k in offsets]
    loads = measures[max_offset]  # tooth 0
    factor = factor or DirectSolver(central.stiffness, "auto", positive_definite=model.hub == "fixed")
    reduced_loads = (central.transformation.T @ loads).tocsc()
    table = np.zeros((len(offsets), loads.shape[1], loads.shape[1]))  # (K, load, measure)
    for start in range(0, loads.shape[1], SOLVE_CHUNK):
        chunk = slice(start, min(start + SOLVE_CHUNK, loads.shape[1]))
        displacement = central.transformation @ factor.solve(reduced_loads[:, chunk].toarray())
        for k, measure in enumerate(measures):
            table[k, chunk] = (measure.T @ displacement).T
    table = 0.5 * (table + np.transpose(table[::-1], (0, 2, 1)))  # C(0 -> k) = C(k -> 0) = C(0 -> -k)^T
    arm = np.abs(loads.T @ axial_rotation_field(mesh.nodes)).reshape(len(roll), count)
    return FaceFlankCompliance(
        body=mesh.name,
        flank=flank,
        stations=roll,
        strips=np.asarray(strips, dtype=float),
        offsets=offsets,
        table=table.reshape(len(offsets), len(roll), count, len(roll), count),
        moment_arm=arm,
        strip_half_width=strip_half_width,
        dofs=central.stiffness.shape[0],
        solver=factor.method,
    )


__all__ = ["FaceFlankCompliance", "face_flank_compliance", "face_strips", "face_weight_vectors"]
