"""Mesh-in impact ([Du2020]): off-line first contact of the incoming tooth pair, its duration
and force amplitude, applied as a sawtooth pulse once per mesh cycle.

Geometry (transverse plane, derived here; [Du2020] prints the same triangle construction).
Pinion centre O_p at the origin, gear centre O_g at (a, 0), pinion turning counter-clockwise
and driving. The line of action (LOA) leaves the pinion base circle at T1 = r_bp (cos a_w,
-sin a_w) in the direction d = (sin a_w, cos a_w); the rigid conjugate engagement starts at E,
where the gear tip circle r_ag cuts it (xi_E = a sin a_w - sqrt(r_ag^2 - r_bg^2) from T1).

* A pinion involute flank is the set of points P with the invariant
  I(P) = polar angle(P) + inv(alpha_P) = c + theta_p, alpha_P = arccos(r_bp / |P|)
  (polar angle minus alpha_P is the tangent point of P on the base circle, plus the roll
  angle tan(alpha_P); a pinion rotation theta_p moves the contact along d by r_bp theta_p).
* Under the torque the loaded pairs deflect by delta_t = F_t / k_r along the transverse LOA
  (F_t = T_p / r_bp, k_r the transverse stiffness of the pairs carrying the load just before
  mesh-in, i.e. the cycle minimum of k1 cos^2(beta_b)): the gear lags its rigid position by
  delta_t / r_bg. [Du2020] writes the lag as delta / r_ag; a deflection along the LOA turns a
  gear by delta / r_bg, which nlrom uses.
* With pinion angle theta_p (0 at rigid engagement) the gear tip corner is E rotated about
  O_g by the gear angle -u theta_p + delta_t / r_bg (u = r_bp / r_bg). First contact D is the
  root theta_D < 0 of I(D(theta_p)) - I(E) - theta_p = 0: the tip corner meets the pinion
  flank off the LOA, before E. Steady mesh is reached when the tip corner arrives on the LOA
  at E, i.e. gear angle 0, theta_p = delta_t / r_bp. The impact lasts
  Delta phi_p = delta_t / r_bp - theta_D of pinion rotation, Delta t = Delta phi_p / omega_p,
  a fixed fraction Delta tau = z_p Delta phi_p / (2 pi) of the mesh period.
* The contact normal at D is the pinion flank normal, tangent to the pinion base circle; the
  angle theta_s between it and the LOA is the turn of the tangent point. The normal approach
  velocity is v_s = omega_p (r_bp - u r'_g), r'_g the arm of that normal about O_g (zero on
  the LOA, where r'_g = r_bg).
* Force: the kinetic energy of the relative motion along the normal, 1/2 m_s v_s^2 with
  m_s = I_p I_g / (I_p r'_g^2 + I_g r_bp^2), is stored in the compliances q_s (the incoming
  single pair, ISO 6336 c' b, transverse) in series with q_r cos^2(theta_s) (the loaded pairs,
  1 / k_r, projected on the impact normal): F_s = v_s sqrt(m_s / (q_s + q_r cos^2 theta_s)),
  [Du2020]'s formula with the base radius as the pinion's arm (the paper prints r_p).
* Pulse: F_s(t) = F_s (1 - tau / Delta tau) for a mesh-cycle fraction tau in [0, Delta tau)
  after each mesh-in (v_s and hence the force are largest at first contact and vanish on
  the LOA), 0 elsewhere; F_s scales with omega_p. The mesh-in sits at the origin of the mesh
  phase (tau = 0). It is a transverse tooth force along the LOA: nlrom adds it to the
  transverse mesh force F cos(beta_b) in the y and torsion equations ([Du2020] writes it in the
  torsion equations only; a force between the teeth loads the bearings too).

The construction is transverse: a helical tooth enters across the face gradually; [Du2020]
applies the transverse result to its helical pair, and nlrom does the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from nlrom.errors import NlromInputError
from nlrom.geometry import pair_geometry
from nlrom.geometry.involute import flank_invariant
from nlrom.stiffness.iso6336 import iso6336_mesh_stiffness


@dataclass(frozen=True)
class MeshInImpact:
    """Result of :func:`mesh_in_impact` (SI, transverse plane)."""

    deflection: float  #: delta_t (m)
    first_contact_angle: float  #: theta_D (rad of pinion rotation, < 0)
    duration_angle: float  #: Delta phi_p (rad)
    duration_fraction: float  #: Delta tau = z_p Delta phi_p / (2 pi)
    first_contact_point: tuple  #: D (x, y) in the fixed frame (m)
    normal_angle: float  #: theta_s between impact normal and LOA (rad)
    gear_arm: float  #: r'_g (m)
    velocity_per_speed: float  #: v_s / omega_p (m per rad)
    effective_mass: float  #: m_s (kg)
    compliance: float  #: q_s + q_r cos^2(theta_s) (m/N)
    force_per_speed: float  #: F_s / omega_p (N s / rad)

    def duration(self, pinion_speed: float) -> float:
        return self.duration_angle / pinion_speed

    def force(self, pinion_speed: float) -> float:
        return self.force_per_speed * pinion_speed

    def summary(self, pinion_speed: float | None = None) -> dict:
        out = {
            "deflection_um": self.deflection * 1e6,
            "first_contact_angle_deg": math.degrees(self.first_contact_angle),
            "duration_angle_deg": math.degrees(self.duration_angle),
            "duration_fraction": self.duration_fraction,
            "normal_angle_deg": math.degrees(self.normal_angle),
            "velocity_per_speed_m": self.velocity_per_speed,
            "effective_mass_kg": self.effective_mass,
            "compliance_m_per_N": self.compliance,
            "force_per_speed_N_s": self.force_per_speed,
        }
        if pinion_speed is not None:
            out.update(
                {
                    "duration_s": self.duration(pinion_speed),
                    "force_N": self.force(pinion_speed),
                    "impact_velocity_m_s": self.velocity_per_speed * pinion_speed,
                }
            )
        return out


def _rotate(point, centre, angle):
    c, s = math.cos(angle), math.sin(angle)
    x, y = point[0] - centre[0], point[1] - centre[1]
    return (centre[0] + c * x - s * y, centre[1] + s * x + c * y)


def engagement_geometry(
    r_bp: float,
    r_bg: float,
    r_ag: float,
    centre_distance: float,
    pressure_angle: float,
    deflection: float,
    pinion_teeth: int,
) -> dict:
    """theta_D, Delta phi_p, D, theta_s, r'_g and v_s / omega_p for a transverse deflection
    ``deflection`` (see the module docstring); plain geometry, no case needed."""
    a, aw = centre_distance, pressure_angle
    u = r_bp / r_bg
    t1 = (r_bp * math.cos(aw), -r_bp * math.sin(aw))
    d = (math.sin(aw), math.cos(aw))
    xi_e = a * math.sin(aw) - math.sqrt(r_ag**2 - r_bg**2)
    e = (t1[0] + xi_e * d[0], t1[1] + xi_e * d[1])
    og = (a, 0.0)
    lag = deflection / r_bg
    i_e = float(flank_invariant(*e, r_bp))

    def tip(theta_p):
        return _rotate(e, og, -u * theta_p + lag)

    def h(theta_p):
        return float(flank_invariant(*tip(theta_p), r_bp)) - i_e - theta_p

    # h > 0 before contact (tip corner outside the pinion tooth), h(0) < 0 once the gear lags:
    # h has a double root at 0 for delta = 0 (the tip corner touches the flank at E only)
    if deflection <= 0.0:
        theta_d = 0.0
    else:
        lo = -1e-4
        while h(lo) <= 0.0:
            lo *= 2.0
            if lo < -2 * math.pi / pinion_teeth:
                raise ValueError("no off-line first contact within one angular pitch; deflection too large")
        theta_d = brentq(h, lo, 0.0, xtol=1e-16, rtol=4 * np.finfo(float).eps)
    point = tip(theta_d)
    r = math.hypot(*point)
    tangent_angle = math.atan2(point[1], point[0]) - math.acos(r_bp / r)
    normal_angle = tangent_angle - (-aw)  # the LOA's tangent point T1 sits at -a_w
    n = (-math.sin(tangent_angle), math.cos(tangent_angle))  # flank normal, counter-clockwise sense
    arm_g = abs((point[0] - og[0]) * n[1] - (point[1] - og[1]) * n[0])
    end = deflection / r_bp
    return {
        "first_contact_angle": theta_d,
        "duration_angle": end - theta_d,
        "duration_fraction": pinion_teeth * (end - theta_d) / (2 * math.pi),
        "first_contact_point": point,
        "normal_angle": normal_angle,
        "gear_arm": arm_g,
        "velocity_per_speed": r_bp - u * arm_g,
    }


def mesh_in_impact(model, case, pair=None) -> MeshInImpact:
    """Mesh-in impact of a model of ``case`` at its pinion torque; ``model`` carries the
    stiffness-varying k1 (the transverse stiffness before mesh-in is its cycle minimum)."""
    pair = pair or pair_geometry(case)
    torque = model.pinion_torque
    cos2 = math.cos(model.base_helix_angle) ** 2
    k_r = float(model.drive_stiffness.one_cycle(2048)[1].min()) * cos2  # transverse, before mesh-in
    deflection = torque / model.pinion_base_radius / k_r
    geometry = engagement_geometry(
        model.pinion_base_radius,
        model.gear_base_radius,
        pair.gear.tip_radius,
        pair.centre_distance,
        pair.working_pressure_angle,
        deflection,
        model.pinion_teeth,
    )
    single = iso6336_mesh_stiffness(case, pair)["single_stiffness_N_per_mm_um"] * pair.face_width * 1e9
    q_s, q_r = 1.0 / single, 1.0 / k_r
    compliance = q_s + q_r * math.cos(geometry["normal_angle"]) ** 2
    i_p, i_g, arm = model.pinion_inertia, model.gear_inertia, geometry["gear_arm"]
    mass = i_p * i_g / (i_p * arm**2 + i_g * model.pinion_base_radius**2)
    force = geometry["velocity_per_speed"] * math.sqrt(mass / compliance)
    return MeshInImpact(
        deflection,
        geometry["first_contact_angle"],
        geometry["duration_angle"],
        geometry["duration_fraction"],
        geometry["first_contact_point"],
        geometry["normal_angle"],
        arm,
        geometry["velocity_per_speed"],
        mass,
        compliance,
        force,
    )


def sawtooth(tau, fraction: float):
    """Unit pulse shape 1 - tau / Delta tau on [0, Delta tau) of each cycle (tau in cycles)."""
    t = np.mod(tau, 1.0)
    return np.where(t < fraction, 1.0 - t / fraction, 0.0)


EXCITATIONS = ("stiffness", "impact", "combined")


def with_excitation(model, case, excitation: str, pair=None):
    """The model with [Du2020]'s excitation switch applied: ``stiffness`` k1(phi) only,
    ``impact`` the mean stiffness on both flanks plus the impact pulse, ``combined`` both.
    The impact is computed on the stiffness-varying model (k_r from k1)."""
    if excitation not in EXCITATIONS:
        raise NlromInputError(f"excitation {excitation!r}: allowed: one of {', '.join(EXCITATIONS)}")
    base = model.with_changes(impact_force_per_speed=0.0, impact_fraction=0.0)
    if excitation == "stiffness":
        return base
    impact = mesh_in_impact(base, case, pair)
    out = base.with_changes(impact_force_per_speed=impact.force_per_speed, impact_fraction=impact.duration_fraction)
    if excitation == "impact":
        out = out.with_changes(
            drive_stiffness=base.drive_stiffness.constant(), back_stiffness=base.back_stiffness.constant()
        )
    return out
