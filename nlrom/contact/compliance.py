"""Flank compliance of one FE body (2D), tabulated along the line of action.

A contact load on a flank acts as a uniform pressure over an arc-length strip of half-width c
centred on the contact point (consistent nodal forces through the flank's quadratic edges),
in the direction of the line of action into the body. Its "displacement" is the same weighted
mean of the nodal displacements along that direction, which makes the compliance symmetric
(Maxwell-Betti) and mesh-independent once the strip is resolved. The hub is held
(``fixed`` central node): the rigid rotation of the pinion is the LTCA's unknown.

The loads are applied at M stations of roll distance rho (distance from the body's own
base-circle tangent point along the line of action; involute arc length s = rho^2 / (2 r_b))
on tooth 0, one factorisation and M solves per body and flank; the response is measured at the
same stations on teeth -D..D. By cyclic symmetry this is the compliance of any tooth pair of
teeth j and j + Delta; a cubic spline in (rho_load, rho_measure) interpolates between stations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla
from scipy.interpolate import RectBivariateSpline

from nlrom.fe.body_model import BodyModel
from nlrom.fe.rigid_body import axial_rotation_field
from nlrom.geometry.gear import GearGeometry

_GAUSS_T, _GAUSS_W = np.polynomial.legendre.leggauss(6)


def load_direction(gear: GearGeometry, flank: str, roll_distance, tooth: int = 0) -> np.ndarray:
    """Unit vector (local frame) of a contact force pressing into the flank at roll distance rho.

    The involute's normal at roll angle u = rho / r_b is the tangent of the base circle at the
    polar angle eta_b - u (drive flank; the coast flank is its mirror image y -> -y); the force
    points into the tooth: d = (sin(eta_b - u), -cos(eta_b - u)) on the drive flank."""
    angle = gear.base_half_angle - np.asarray(roll_distance) / gear.base_radius
    direction = np.stack([np.sin(angle), -np.cos(angle) if flank == "drive" else np.cos(angle)], axis=-1)
    turn = tooth * gear.angular_pitch
    c, s = math.cos(turn), math.sin(turn)
    return direction @ np.array([[c, s], [-s, c]])


def quadratic_integrals(coordinates: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """int_lo^hi N_a(s) ds of the quadratic 1D shape functions of nodes at ``coordinates``
    (ordered; elements (0,1,2), (2,3,4), ...), for the part of [lo, hi] inside them."""
    weights = np.zeros(len(coordinates))
    for e in range(0, len(coordinates) - 2, 2):
        s0, s2 = coordinates[e], coordinates[e + 2]
        a, b = max(lo, s0), min(hi, s2)
        if b <= a:
            continue
        s = 0.5 * (a + b) + 0.5 * (b - a) * _GAUSS_T
        t = -1.0 + 2.0 * (s - s0) / (s2 - s0)
        shape = np.stack([0.5 * t * (t - 1.0), 1.0 - t * t, 0.5 * t * (t + 1.0)])
        weights[e : e + 3] += shape @ (_GAUSS_W * 0.5 * (b - a))
    return weights


def strip_weights(arc_length: np.ndarray, centre: float, half_width: float) -> np.ndarray:
    """Weights w_a = int_strip N_a ds / |strip| of the flank nodes (ordered along the flank,
    quadratic edges (0,1,2), (2,3,4), ...) for a uniform load on [centre - c, centre + c]
    clipped to the flank; they sum to 1."""
    weights = quadratic_integrals(arc_length, centre - half_width, centre + half_width)
    return weights / weights.sum()


def contact_weight_vectors(
    mesh, gear: GearGeometry, flank: str, roll, tooth: int, strip_half_width: float
) -> np.ndarray:
    """(2 n_nodes, len(roll)) full-mesh vectors w: the nodal forces of a unit contact load at
    each roll distance on ``tooth``'s ``flank`` flank, and the weights of its displacement."""
    roll = np.atleast_1d(np.asarray(roll, dtype=float))
    ids = mesh.node_groups[f"{flank}_flank"][tooth % mesh.teeth]
    radius = np.hypot(*mesh.nodes[mesh.node_groups[f"{flank}_flank"][0]].T)
    arc_length = (radius**2 - gear.base_radius**2) / (2.0 * gear.base_radius)
    weights = np.array([strip_weights(arc_length, r * r / (2 * gear.base_radius), strip_half_width) for r in roll])
    direction = load_direction(gear, flank, roll, tooth)
    vectors = np.zeros((2 * len(mesh.nodes), len(roll)))
    for comp in range(2):
        vectors[2 * ids + comp] = weights.T * direction[:, comp]
    return vectors


@dataclass(frozen=True)
class FlankCompliance:
    """Compliance table of one body's drive or coast flanks (m/N, FE thickness ``thickness``).

    ``table[k, i, j]``: mean normal displacement at station j of tooth ``offsets[k]`` under a
    unit strip load at station i of tooth 0."""

    body: str
    flank: str
    stations: np.ndarray
    offsets: np.ndarray
    table: np.ndarray
    moment_arm: np.ndarray  #: (stations,) a = |w^T r|, the load's lever arm about the axis (~ r_b)
    thickness: float
    strip_half_width: float

    def __post_init__(self):
        splines = [RectBivariateSpline(self.stations, self.stations, t, kx=3, ky=3) for t in self.table]
        object.__setattr__(self, "_splines", splines)

    def arm(self, roll) -> np.ndarray:
        """Lever arm of a contact load at roll distance rho: the normal displacement of the
        loaded strip under a unit rigid rotation (r_b exactly for a point load on the
        involute; the strip clipped at a flank end moves its centroid)."""
        return np.interp(roll, self.stations, self.moment_arm)

    def point_arm(self, roll, axial) -> np.ndarray:
        """:meth:`arm` of contact points (the same on every slice)."""
        return self.arm(roll)

    def point_matrix(self, tooth, roll, axial, teeth: int) -> np.ndarray:
        """C[i, j]: displacement at contact point i under a unit load at point j (per FE
        thickness), points given by tooth, roll distance and axial position; the slices across
        a helical face are independent (zero between slices)."""
        out = np.zeros((len(tooth), len(tooth)))
        for i in range(len(tooth)):
            for j in np.flatnonzero(axial == axial[i]):
                out[i, j] = self(tooth_offset(tooth[j], tooth[i], teeth), roll[j], roll[i])
        return out

    def __call__(self, offset: int, roll_load, roll_measure) -> np.ndarray:
        """Interpolated compliance between teeth ``offset`` apart (0 beyond the table)."""
        k = int(offset) - int(self.offsets[0])
        if not 0 <= k < len(self.offsets):
            return np.zeros(np.broadcast(roll_load, roll_measure).shape)
        return self._splines[k].ev(roll_load, roll_measure)


def tooth_offset(loaded: int, measured: int, teeth: int) -> int:
    """The offset of tooth ``measured`` from tooth ``loaded`` on a body of ``teeth`` teeth, in
    -z/2..z/2 (the index of the cyclic-symmetric compliance tables)."""
    d = (measured - loaded) % teeth
    return d - teeth if d > teeth // 2 else d


def station_grid(roll_range: tuple[float, float], stations: int, include: float | None = None) -> np.ndarray:
    """``stations`` equally spaced roll distances over ``roll_range``; the interior station
    nearest to ``include`` (if given and inside the range) is moved onto it, so the table holds
    that point exactly (the pitch point of the compliance breakdown)."""
    roll = np.linspace(roll_range[0], roll_range[1], stations)
    if include is not None and roll[0] < include < roll[-1]:
        k = int(np.clip(np.argmin(np.abs(roll - include)), 1, stations - 2))
        roll[k] = include
    return roll


def flank_compliance(
    model: BodyModel,
    gear: GearGeometry,
    flank: str,
    roll_range: tuple[float, float],
    strip_half_width: float,
    stations: int = 48,
    max_offset: int = 3,
    factor=None,
    include: float | None = None,
) -> FlankCompliance:
    """Tabulate the compliance of ``flank`` flanks of a hub-fixed body (module docstring).

    ``factor``: a factorisation of the body's central-node stiffness to reuse (else splu);
    ``include``: a roll distance the stations must hold (:func:`station_grid`)."""
    mesh, central = model.mesh, model.central
    if mesh.dim != 2:
        raise ValueError("the flank compliance is tabulated on 2D bodies")
    roll = station_grid(roll_range, stations, include)

    def measure_vectors(tooth: int) -> np.ndarray:
        return contact_weight_vectors(mesh, gear, flank, roll, tooth, strip_half_width)

    loads = measure_vectors(0)
    factor = factor or spla.splu(central.stiffness.tocsc())
    displacement = central.transformation @ factor.solve(central.transformation.T @ loads)
    offsets = np.arange(-max_offset, max_offset + 1)
    table = np.stack([measure_vectors(int(k)).T @ displacement for k in offsets])  # (offsets, meas, load)
    table = np.transpose(table, (0, 2, 1))
    arm = np.abs(loads.T @ axial_rotation_field(mesh.nodes))
    return FlankCompliance(
        body=mesh.name,
        flank=flank,
        stations=roll,
        offsets=offsets,
        table=table,
        moment_arm=arm,
        thickness=float(np.median(mesh.element_thickness[mesh.element_region == 2])),
        strip_half_width=strip_half_width,
    )
