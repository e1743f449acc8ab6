"""Pair kinematics: centre distance, working pressure angle, contact ratios, line of action,
and the contact points of every tooth pair at a mesh position.

Pair frame (transverse plane): pinion centre O1 = (0, 0), gear centre O2 = (a, 0). The pinion
turns counter-clockwise (positive phi_p), the gear clockwise (positive phi_g); a gear point with
local coordinates x_l is at O2 + R(pi - phi_g) x_l, so tooth 0 of the gear faces the pinion.

Drive line of action: from T1 = r_b1 (cos a_w, -sin a_w) on the pinion base circle in the
direction n_d = (sin a_w, cos a_w) to T2 on the gear base circle, length L = a sin a_w.
The coast line of action is its mirror image (y -> -y). A point of the drive line at distance
xi from T1 touches pinion tooth j when (involute unwound clockwise from eta_b1)

    xi = r_b1 (eta_b1 + phi_p + 2 pi j / z1 + a_w)

and the gear's drive flank of tooth k when L - xi = r_b2 (eta_b2 - phi_g + 2 pi k / z2 + a_w).
The coast line is the mirror image: phi -> -phi, j -> -j. The mesh cycle is one transverse base
pitch p_bt along the line of action; mesh position tau in [0, 1) puts pair j = 0 at
xi = xi_A + tau p_bt, xi_A being the start of active contact (gear tip circle).

Tip-corner contact. Outside the nominal path [xi_A, xi_E] a pair can still touch where the
tip corner of one tooth meets the other's flank (off the line of action), once the teeth have
deflected by the corner's rigid separation (:meth:`PairGeometry.corner_separation`). A pair is
therefore a contact over [xi_A - d_A, xi_E + d_E], the windows where that separation is at most
``[contact] corner_contact_gap_um``; there the load acts at the corner (the gear tip before
xi_A, the pinion tip after xi_E) and at the mating flank point it faces
(:meth:`PairGeometry.load_rolls`). Without it a loaded pair enters the mesh with the whole
deflection of the others as an overlap, in one step.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from nlrom.case import Case
from nlrom.geometry.gear import GearGeometry, GeometryError, build_gear_geometry, tooth_profile
from nlrom.geometry.involute import flank_invariant, involute, inverse_involute

FLANKS = ("drive", "coast")


@dataclass(frozen=True)
class ContactPoint:
    """One tooth pair's contact point on one flank at one axial position (SI)."""

    flank: str
    pinion_tooth: int
    gear_tooth: int
    axial_position: float
    line_of_action_distance: float  #: from T1 (drive) or T1' (coast)
    pinion_radius: float
    pinion_roll_angle: float
    gear_radius: float
    gear_roll_angle: float
    point: tuple[float, float]  #: pair-frame coordinates


@dataclass(frozen=True)
class PairGeometry:
    pinion: GearGeometry
    gear: GearGeometry
    centre_distance: float
    working_pressure_angle: float
    zero_backlash_centre_distance: float
    backlash: float  #: total circumferential backlash on the operating pitch circle j_wt
    transverse_contact_ratio: float
    overlap_ratio: float
    face_width: float
    line_of_action_length: float  #: T1 T2 = a sin(a_w)
    active_start: float  #: xi_A, from T1
    active_end: float  #: xi_E, from T1
    corner_window_start: float = 0.0  #: d_A: roll before xi_A over which the gear's tip corner is a contact
    corner_window_end: float = 0.0  #: d_E: roll after xi_E over which the pinion's tip corner is a contact

    def with_corner_margin(self, margin: float) -> "PairGeometry":
        """The pair with both corner windows (where not off) longer by ``margin``: a model
        sampled every p_b / N keeps each corner pair from a position where its separation is
        at least the window's gap, so that it never appears (or leaves) already touching."""
        if self.corner_window_start == 0 and self.corner_window_end == 0:
            return self
        return dataclasses.replace(
            self,
            corner_window_start=self.corner_window_start + margin,
            corner_window_end=self.corner_window_end + margin,
        )

    def clipped_roll(self, xi):
        """xi on the nominal path, its nearer end in a corner window (the flank end that the
        tip corner is: the curvature of the local contact law is taken there)."""
        return np.clip(xi, self.active_start, self.active_end)

    def reduced_radius(self, xi) -> np.ndarray:
        """R* = rho1 rho2 / (rho1 + rho2) of pair xi's involutes (rho1 = xi, rho2 = L - xi), at
        the path's end for a tip corner (:meth:`clipped_roll`): the curvature of its local law."""
        end = self.clipped_roll(xi)
        return end * (self.line_of_action_length - end) / self.line_of_action_length

    def corner_separation(self, xi) -> np.ndarray:
        """Rigid separation of the tip corner of pair xi from the mating flank, along that
        flank's normal (0 on the nominal path): the gear's tip corner against the pinion flank
        before xi_A, the pinion's against the gear flank after xi_E (:func:`corner_contact`)."""
        return self._corners(xi)[0]

    def load_rolls(self, xi) -> tuple[np.ndarray, np.ndarray]:
        """Roll distances (pinion's from T1, gear's from T2) of the points of both flanks where
        pair xi carries its load: (xi, L - xi) on the nominal path; in a corner window the tip
        corner's end of the path on its own body and, on the mating flank, the foot of the
        normal from the corner (:func:`corner_contact`)."""
        _, pinion, gear = self._corners(xi)
        return pinion, gear

    def load_point(self, xi: float, flank: str = "drive") -> np.ndarray:
        """Pair-frame point where pair xi carries its load: on the line of action on the nominal
        path; in a corner window the tip corner, turned about its own centre from the path's
        end by the roll still to go (gear, before xi_A) or gone (pinion, after xi_E)."""
        a_w, ys = self.working_pressure_angle, 1.0 if flank == "drive" else -1.0
        end = min(max(xi, self.active_start), self.active_end)
        point = self.pinion.base_radius * np.array([math.cos(a_w), -ys * math.sin(a_w)]) + end * np.array(
            [math.sin(a_w), ys * math.cos(a_w)]
        )
        if xi < self.active_start:  # the gear turned back (counter-clockwise on the drive line)
            centre, turn = np.array([self.centre_distance, 0.0]), (self.active_start - xi) / self.gear.base_radius
        elif xi > self.active_end:  # the pinion turned on (counter-clockwise on the drive line)
            centre, turn = np.zeros(2), (xi - self.active_end) / self.pinion.base_radius
        else:
            return point
        c, s = math.cos(ys * turn), math.sin(ys * turn)
        x, y = point - centre
        return centre + np.array([c * x - s * y, s * x + c * y])

    def _corners(self, xi):
        xi = np.asarray(xi, dtype=float)
        p, g, a, a_w = self.pinion, self.gear, self.centre_distance, self.working_pressure_angle
        length = self.line_of_action_length
        before = np.minimum(xi, self.active_start)
        gap_a, foot_a = corner_contact(p.base_radius, g.base_radius, a, a_w, self.active_start, before)
        after = np.minimum(length - xi, length - self.active_end)
        gap_e, foot_e = corner_contact(g.base_radius, p.base_radius, a, a_w, length - self.active_end, after)
        inside = (xi >= self.active_start) & (xi <= self.active_end)
        pinion = np.where(inside, xi, np.where(xi < self.active_start, foot_a, self.active_end))
        gear = np.where(inside, length - xi, np.where(xi > self.active_end, foot_e, length - self.active_start))
        return np.where(xi < self.active_start, gap_a, 0.0) + np.where(xi > self.active_end, gap_e, 0.0), pinion, gear

    @property
    def pitch_point_roll(self) -> float:
        """Pinion roll distance of the pitch point, r_b1 tan(alpha_w) (the gear's: L - it)."""
        return self.pinion.base_radius * math.tan(self.working_pressure_angle)

    @property
    def base_pitch(self) -> float:
        return self.pinion.base_pitch

    @property
    def gear_ratio(self) -> float:
        return self.gear.teeth / self.pinion.teeth

    @property
    def backlash_line_of_action(self) -> float:
        """Transverse backlash along the line of action: j_bt = j_wt cos(a_w)."""
        return self.backlash * math.cos(self.working_pressure_angle)

    @property
    def working_pitch_radii(self) -> tuple[float, float]:
        c = math.cos(self.working_pressure_angle)
        return self.pinion.base_radius / c, self.gear.base_radius / c

    def pinion_angle(self, position: float) -> float:
        """phi_p that puts drive pair j = 0 at xi_A + position p_bt (mid-plane)."""
        g = self.pinion
        xi = self.active_start + position * self.base_pitch
        return xi / g.base_radius - g.base_half_angle - self.working_pressure_angle

    def gear_angle(self, pinion_angle: float, flank: str = "drive") -> float:
        """Rigid gear angle phi_g at which the given flanks just touch (no load).

        Drive: r_b2 phi_g = r_b1 phi_p + r_b1 (eta_b1 - inv a_w) + r_b2 (eta_b2 - inv a_w).
        Coast: the gear turned on (forward) by j_bt / r_b2."""
        p, g, inv_w = self.pinion, self.gear, involute(self.working_pressure_angle)
        offset = (
            p.base_radius * (p.base_half_angle - inv_w) + g.base_radius * (g.base_half_angle - inv_w)
        ) / g.base_radius
        if flank == "coast":
            offset += self.backlash_line_of_action / g.base_radius
        return pinion_angle * p.base_radius / g.base_radius + offset

    def contact_points(
        self, position: float, flank: str = "drive", axial_positions=(0.0,), nominal: bool = False
    ) -> list[ContactPoint]:
        """Contact points of all tooth pairs in contact at mesh position ``position``, with the
        corner windows (module docstring) unless ``nominal``.

        Helical gears: the pinion section at axial position w is turned by w tan(beta) / r_1,
        which moves its contact point along the line of action by w tan(beta_b) (sign of the
        pinion's hand)."""
        if flank not in FLANKS:
            raise ValueError(f"flank must be one of {FLANKS}, not {flank!r}")
        p, g = self.pinion, self.gear
        phi_p = self.pinion_angle(position)
        alpha_w = self.working_pressure_angle
        points = []
        for w in axial_positions:
            twist = float(p.twist_angle(w))
            sign = 1.0 if flank == "drive" else -1.0
            # xi of tooth j = base + j p_bt (drive) or base - j p_bt (coast)
            base = p.base_radius * (p.base_half_angle + sign * (phi_p + twist) + alpha_w)
            start = self.active_start - (0.0 if nominal else self.corner_window_start)
            end = self.active_end + (0.0 if nominal else self.corner_window_end)
            j_lo = math.ceil((start - base) / self.base_pitch - 1e-12)
            j_hi = math.floor((end - base) / self.base_pitch + 1e-12)
            for n in range(j_lo, j_hi + 1):
                xi = base + n * self.base_pitch
                # pair n: pinion tooth sign n; its mate is gear tooth -n (drive) or 1 + n (coast),
                # both taken modulo their own tooth counts from the unwrapped n
                pinion_tooth = int(sign * n) % p.teeth
                gear_tooth = (-n if flank == "drive" else 1 + n) % g.teeth
                points.append(self._contact_point(flank, int(pinion_tooth), int(gear_tooth), w, xi))
        return points

    def _contact_point(self, flank, pinion_tooth, gear_tooth, w, xi) -> ContactPoint:
        p, g, a_w = self.pinion, self.gear, self.working_pressure_angle
        along_gear = self.line_of_action_length - xi
        ys = 1.0 if flank == "drive" else -1.0
        t1 = np.array([p.base_radius * math.cos(a_w), -ys * p.base_radius * math.sin(a_w)])
        direction = np.array([math.sin(a_w), ys * math.cos(a_w)])
        point = t1 + xi * direction
        return ContactPoint(
            flank=flank,
            pinion_tooth=pinion_tooth,
            gear_tooth=gear_tooth,
            axial_position=float(w),
            line_of_action_distance=float(xi),
            pinion_radius=math.hypot(p.base_radius, xi),
            pinion_roll_angle=xi / p.base_radius,
            gear_radius=math.hypot(g.base_radius, along_gear),
            gear_roll_angle=along_gear / g.base_radius,
            point=(float(point[0]), float(point[1])),
        )

    def gear_to_pair_frame(self, local_points: np.ndarray, gear_angle: float) -> np.ndarray:
        """Gear-local points -> pair frame: O2 + R(pi - phi_g) x_l."""
        angle = math.pi - gear_angle
        c, s = math.cos(angle), math.sin(angle)
        x, y = local_points[..., 0], local_points[..., 1]
        return np.stack([self.centre_distance + c * x - s * y, s * x + c * y], axis=-1)


def corner_contact(
    flank_base_radius, corner_base_radius, centre_distance, pressure_angle, corner_end, roll
) -> tuple[np.ndarray, np.ndarray]:
    """Rigid separation of a tip corner from the mating flank before the corner's end of the
    nominal path, and the roll distance of the flank point it faces, in the frame of the flank
    body (centre at the origin, turning counter-clockwise; the corner body at (a, 0), turning
    clockwise; line of action from T = r_bf (cos a_w, -sin a_w) along (sin a_w, cos a_w)).

    The flank body's involutes are parallel curves with the base-circle tangents as common
    normals: a point C at radius r and polar angle psi lies on the flank that crosses the line
    of action at xi(C) = r_bf (psi + inv alpha + a_w), cos alpha = r_bf / r, and a turn delta of
    the flank body moves every flank by r_bf delta along its normal. The corner reaches the line
    of action at ``corner_end``; at roll u before it, it sits turned back by (corner_end - u) /
    r_bc about the corner body's centre. Its separation g = xi(C) - u is the flank body's rigid
    turn (times r_bf) that closes it, exact for the flank body and to first order in the window
    for the corner body; it starts as (corner_end - u)^2 (zero slope: conjugate action at the
    end of the path). The flank point it faces is the foot of that normal, at roll
    sqrt(r^2 - r_bf^2) - g."""
    u = np.asarray(roll, dtype=float)
    tangent = flank_base_radius * np.array([math.cos(pressure_angle), -math.sin(pressure_angle)])
    direction = np.array([math.sin(pressure_angle), math.cos(pressure_angle)])
    end = tangent + corner_end * direction - np.array([centre_distance, 0.0])
    turn = (corner_end - u) / corner_base_radius
    x = centre_distance + np.cos(turn) * end[0] - np.sin(turn) * end[1]
    y = np.sin(turn) * end[0] + np.cos(turn) * end[1]
    gap = flank_base_radius * (flank_invariant(x, y, flank_base_radius) + pressure_angle) - u
    return gap, np.sqrt(np.maximum(x * x + y * y - flank_base_radius**2, 0.0)) - gap


def corner_window(
    flank_base_radius, corner_base_radius, centre_distance, pressure_angle, corner_end, gap: float, longest: float
) -> float:
    """Roll d before ``corner_end`` at which the corner separation reaches ``gap`` (at most
    ``longest``; 0 for gap 0)."""
    if gap <= 0:
        return 0.0
    separation = lambda d: (
        float(
            corner_contact(
                flank_base_radius, corner_base_radius, centre_distance, pressure_angle, corner_end, corner_end - d
            )[0]
        )
        - gap
    )
    if separation(longest) <= 0:
        return longest
    return float(scipy.optimize.brentq(separation, 0.0, longest, xtol=1e-12))


def working_pressure_angle_from_shifts(case: Case) -> float:
    """inv a_wt = inv a_t + 2 tan(a_n) (x1 + x2) / (z1 + z2) (zero-backlash meshing)."""
    p, g = case.pinion, case.gear
    alpha_t = math.atan(math.tan(p.pressure_angle) / math.cos(p.helix_angle))
    value = involute(alpha_t) + 2 * math.tan(p.pressure_angle) * (p.profile_shift + g.profile_shift) / (
        p.teeth + g.teeth
    )
    return inverse_involute(value)


def pair_geometry(case: Case) -> PairGeometry:
    """Build both gears (teeth thinned for the backlash) and the pair kinematics; a geometry that
    cannot be built is refused naming the case file first, as a bad key is
    (:class:`GeometryError`)."""
    try:
        return _pair_geometry(case)
    except GeometryError as err:
        raise GeometryError(f"{case.path}: {err}") from None


def _pair_geometry(case: Case) -> PairGeometry:
    p_spec, g_spec = case.pinion, case.gear
    beta = p_spec.helix_angle
    alpha_n = p_spec.pressure_angle
    alpha_t = math.atan(math.tan(alpha_n) / math.cos(beta))
    m_t = p_spec.module / math.cos(beta)
    r1, r2 = m_t * p_spec.teeth / 2, m_t * g_spec.teeth / 2
    alpha_w0 = working_pressure_angle_from_shifts(case)
    a0 = (r1 + r2) * math.cos(alpha_t) / math.cos(alpha_w0)
    a = case.pair.centre_distance or a0
    cos_w = (r1 + r2) * math.cos(alpha_t) / a
    if cos_w >= 1.0:
        raise GeometryError(
            f"[pair] centre_distance_mm = {a * 1e3:g}: below the base-circle sum; "
            f"allowed: above {(r1 + r2) * math.cos(alpha_t) * 1e3:.4f} mm"
        )
    alpha_w = math.acos(cos_w)
    # unthinned thickness on the working pitch circles and the backlash they leave
    rw1, rw2 = r1 * math.cos(alpha_t) / cos_w, r2 * math.cos(alpha_t) / cos_w

    def working_thickness(spec, r, rw):
        s_ref = m_t * (math.pi / 2 + 2 * spec.profile_shift * math.tan(alpha_n))
        return 2 * rw * (s_ref / (2 * r) + involute(alpha_t) - involute(alpha_w))

    geometric_backlash = (
        2 * math.pi * rw1 / p_spec.teeth - working_thickness(p_spec, r1, rw1) - working_thickness(g_spec, r2, rw2)
    )
    if geometric_backlash < -1e-12:
        raise GeometryError(
            f"[pair] centre_distance_mm = {a * 1e3:g}: the teeth interfere; allowed: at "
            f"least the zero-backlash distance {a0 * 1e3:.4f} mm"
        )
    extra = case.pair.backlash - geometric_backlash  # made by thinning, measured on working circles
    share = case.pair.backlash_share_pinion
    pinion = build_gear_geometry("pinion", p_spec, share * extra * r1 / rw1)
    gear = build_gear_geometry("gear", g_spec, (1 - share) * extra * r2 / rw2)

    length = a * math.sin(alpha_w)
    xi_end = math.sqrt(pinion.tip_radius**2 - pinion.base_radius**2)
    xi_start = length - math.sqrt(gear.tip_radius**2 - gear.base_radius**2)
    contact_ratio = (xi_end - xi_start) / pinion.base_pitch
    face = min(p_spec.face_width, g_spec.face_width)
    overlap = face * math.sin(abs(beta)) / (math.pi * p_spec.module)
    if contact_ratio < 1.0 and case.pair.centre_distance is not None:
        _check_centre_distance(pinion, gear, a, a0, contact_ratio)
    _check_meshing(pinion, gear, a, length, xi_start, xi_end, contact_ratio)
    gap, longest = case.contact.corner_contact_gap, 0.5 * pinion.base_pitch
    return PairGeometry(
        pinion=pinion,
        gear=gear,
        centre_distance=a,
        working_pressure_angle=alpha_w,
        zero_backlash_centre_distance=a0,
        backlash=case.pair.backlash,
        transverse_contact_ratio=contact_ratio,
        overlap_ratio=overlap,
        face_width=face,
        line_of_action_length=length,
        active_start=xi_start,
        active_end=xi_end,
        corner_window_start=corner_window(pinion.base_radius, gear.base_radius, a, alpha_w, xi_start, gap, longest),
        corner_window_end=corner_window(
            gear.base_radius, pinion.base_radius, a, alpha_w, length - xi_end, gap, longest
        ),
    )


def _check_centre_distance(pinion, gear, a, a0, contact_ratio) -> None:
    """Refuse a given centre distance ``a`` whose contact ratio is below 1 where the zero-backlash
    distance ``a0`` meshes: the line of action a sin(alpha_w) = sqrt(a^2 - (r_b1 + r_b2)^2) may
    exceed the two tip roll lengths by one base pitch at most."""
    tips = math.sqrt(pinion.tip_radius**2 - pinion.base_radius**2) + math.sqrt(gear.tip_radius**2 - gear.base_radius**2)
    reach = tips - pinion.base_pitch  # the longest line of action at a contact ratio of 1
    largest = math.hypot(reach, pinion.base_radius + gear.base_radius) if reach > 0 else 0.0
    if largest >= a0:
        raise GeometryError(
            f"[pair] centre_distance_mm = {a * 1e3:g}: too large for these gears (transverse contact ratio "
            f"{contact_ratio:.4f} < 1, the teeth do not stay in mesh); allowed: {a0 * 1e3:.4f} to "
            f"{largest * 1e3:.4f} mm (from zero backlash to a contact ratio of 1)"
        )


def _check_meshing(pinion, gear, a, length, xi_start, xi_end, contact_ratio) -> None:
    """Contact ratio >= 1, no involute or fillet interference, tip-to-root clearance."""
    if contact_ratio < 1.0:
        raise GeometryError(
            f"[pinion]/[gear] addendum_factor: transverse contact ratio "
            f"{contact_ratio:.4f} < 1, the pair cannot mesh continuously; "
            f"allowed: contact ratio >= 1 (raise the addendum factors)"
        )
    pinion_form = math.sqrt(pinion.form_radius**2 - pinion.base_radius**2)
    gear_form = math.sqrt(gear.form_radius**2 - gear.base_radius**2)
    if xi_start < pinion_form - 1e-12:
        raise GeometryError(
            f"[gear] addendum_factor: interference, the gear tip reaches the pinion below its form "
            f"circle (start of active profile at {math.hypot(pinion.base_radius, max(xi_start, 0)) * 1e3:.4f}"
            f" mm, pinion form radius {pinion.form_radius * 1e3:.4f} mm); allowed: gear tip radius up to "
            f"{math.hypot(gear.base_radius, length - pinion_form) * 1e3:.4f} mm"
        )
    if length - xi_end < gear_form - 1e-12:
        raise GeometryError(
            f"[pinion] addendum_factor: interference, the pinion tip reaches the gear below its form "
            f"circle (gear form radius {gear.form_radius * 1e3:.4f} mm); allowed: pinion tip radius up "
            f"to {math.hypot(pinion.base_radius, length - gear_form) * 1e3:.4f} mm"
        )
    for tip, root in ((pinion, gear), (gear, pinion)):
        clearance = a - tip.tip_radius - root.root_radius
        if clearance < 0:
            raise GeometryError(
                f"[{tip.name}] addendum_factor: the {tip.name} tip cuts the {root.name} "
                f"root (tip-to-root clearance {clearance * 1e3:.4f} mm); allowed: >= 0"
            )


def profiles(pair: PairGeometry, points_per_curve: int = 48):
    """Tooth profiles of both gears, keyed by body name."""
    return {g.name: tooth_profile(g, points_per_curve) for g in (pair.pinion, pair.gear)}


def _gear_summary(g: GearGeometry) -> dict:
    return {
        "teeth": g.teeth,
        "base_radius_mm": g.base_radius * 1e3,
        "pitch_radius_mm": g.pitch_radius * 1e3,
        "tip_radius_mm": g.tip_radius * 1e3,
        "root_radius_mm": g.root_radius * 1e3,
        "form_radius_mm": g.form_radius * 1e3,
        "transverse_module_mm": g.transverse_module * 1e3,
        "transverse_pressure_angle_deg": math.degrees(g.transverse_pressure_angle),
        "helix_angle_deg": math.degrees(g.helix_angle),
        "base_helix_angle_deg": math.degrees(g.base_helix_angle),
        "reference_thickness_mm": g.reference_thickness * 1e3,
        "tip_thickness_mm": g.tip_thickness * 1e3,
        "thinning_um": g.thinning * 1e6,
    }


def geometry_summary(pair: PairGeometry) -> dict:
    """Derived quantities in engineering units, as ``nlrom geometry --json`` prints them."""
    return {
        "pinion": _gear_summary(pair.pinion),
        "gear": _gear_summary(pair.gear),
        "pair": {
            "centre_distance_mm": pair.centre_distance * 1e3,
            "zero_backlash_centre_distance_mm": pair.zero_backlash_centre_distance * 1e3,
            "working_pressure_angle_deg": math.degrees(pair.working_pressure_angle),
            "transverse_contact_ratio": pair.transverse_contact_ratio,
            "overlap_ratio": pair.overlap_ratio,
            "total_contact_ratio": pair.transverse_contact_ratio + pair.overlap_ratio,
            "gear_ratio": pair.gear_ratio,
            "base_pitch_mm": pair.base_pitch * 1e3,
            "line_of_action_length_mm": pair.line_of_action_length * 1e3,
            "active_start_mm": pair.active_start * 1e3,
            "active_end_mm": pair.active_end * 1e3,
            "backlash_um": pair.backlash * 1e6,
            "backlash_line_of_action_um": pair.backlash_line_of_action * 1e6,
        },
    }
