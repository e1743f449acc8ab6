"""Static loaded tooth contact analysis (LTCA) on the FE compliance of both bodies.

At mesh position tau and pinion torque T, with the gear held and the pinion turned by the
rigid approach s (along the transverse line of action, s = r_b1 theta_p: the static
transmission error, STE), every tooth pair i in contact obeys the unilateral conditions

    a_i theta - e_i = sum_j C_ij F_j + delta_c(F_i)   if F_i > 0,
    a_i theta - e_i <= sum_j C_ij F_j                 if F_i = 0,     sum_i a_i F_i = T,

C_ij = C^p_ij + C^g_ij, C^p and C^g the flank compliances of pinion and gear (:mod:`nlrom.contact.compliance`), delta_c
the local Hertzian approach (:mod:`nlrom.contact.local`), e_i the initial separation from
micro-geometry (tip relief, lead crowning; zero for perfect involutes), a_i the load's lever
arm about the pinion axis (r_b1 for a point load on the involute; the strip-weighted value, see
``FlankCompliance.arm``), STE = r_b1 theta. Forces are transverse
(along the transverse line of action). Helical pairs are cut into thin slices across the face
(independent slices, each the 2D body of thickness b / n with its contact point moved along
the line of action by w tan(beta_b)); they share s. The active set is found by Newton
iterations with pairs dropped when their load goes negative and added when they penetrate.

Mesh stiffness: secant k = (T / r_b1) / STE, tangent k_t = d(T / r_b1) / dSTE
= a^T (C + D)^-1 a / r_b1^2 over the loaded pairs, D = diag(d delta_c / dF). Coast flanks: the same with the coast compliances,
the gear driving the pinion backwards, STE measured from the coast-contact rigid position.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import scipy.sparse.linalg as spla

from nlrom.case import Case, NlromInputError, study_torques
from nlrom.contact.breakdown import body_pitch_compliance, pitch_breakdown
from nlrom.contact.compliance import flank_compliance
from nlrom.contact.local import LocalLaw, max_contact_pressure
from nlrom.fe.body_model import body_model
from nlrom.fe.plane_model import plane_strain_fraction, root_chord
from nlrom.geometry.pair import FLANKS, PairGeometry, pair_geometry
from nlrom.mesh import BodyMesh, body_meshes
from nlrom.stiffness.series import from_samples


@dataclass(frozen=True)
class ContactSetup:
    """Everything the LTCA needs that does not depend on the load."""

    pair: PairGeometry
    compliance: dict  #: (body, flank) -> FlankCompliance
    slices: np.ndarray  #: axial positions of the slice mid-planes
    slice_width: float
    law: LocalLaw
    tip_relief: float
    tip_relief_length: float
    tip_relief_flanks: tuple[str, ...]
    lead_crowning: float
    build_s: float
    pitch_compliance: dict  #: (body, flank) -> BodyPitchCompliance at the pitch point
    specs: dict  #: body -> GearSpec (blank dimensions)
    strain_fraction: dict  #: body -> plane-strain fraction psi of the toothed rim (nlrom.fe.plane_model)
    full_fe_dofs: int  #: FE DoFs of both bodies (2 per node)
    flank_element_size: float


@dataclass(frozen=True)
class FlankLTCA:
    """LTCA of one flank over one mesh cycle, for several torques (SI)."""

    flank: str
    positions: np.ndarray  #: (N,) mesh positions tau in [0, 1)
    torques: np.ndarray  #: (L,) pinion torque
    ste: np.ndarray  #: (L, N) static transmission error along the transverse line of action
    secant_stiffness: np.ndarray  #: (L, N) F / STE
    tangent_stiffness: np.ndarray  #: (L, N) dF / dSTE
    pair_loads: np.ndarray  #: (L, N, P) load of each pair in contact, by contact order (P: most pairs at a position)
    pair_roll: (
        np.ndarray
    )  #: (L, N, P) pinion roll distance xi of the pair (mid-plane; outside [xi_A, xi_E]: tip-corner contact)
    max_pressure: np.ndarray  #: (L, N, P) Hertz peak pressure of each pair
    loaded_pairs: np.ndarray  #: (L, N) number of pairs carrying load

    @property
    def total_force(self) -> np.ndarray:
        return np.nansum(self.pair_loads, axis=2)


def contact_setup(
    case: Case, meshes: dict[str, BodyMesh] | None = None, stations: int = 48, mesh_dir: Path | str = "meshes"
) -> ContactSetup:
    """Meshes (given, or cached in ``mesh_dir``), hub-fixed FE bodies and flank compliance
    tables of both bodies."""
    start = time.perf_counter()
    pair = pair_geometry(case)
    if case.mesh.dim != 2 or (meshes and any(m.dim != 2 for m in meshes.values())):
        raise NlromInputError(
            f"{case.path}: [mesh] dim = 3: the LTCA runs on 2D bodies so far; allowed: 2 "
            "(the 3D face compliance check: nlrom.contact.compliance3d)"
        )
    meshes = meshes or {k: r.body for k, r in body_meshes(case, 2, mesh_dir).items()}
    spec = case.contact
    strip = spec.load_strip_half_width or 0.3 * pair.pinion.normal_module
    length = pair.line_of_action_length
    ranges = {
        "pinion": (pair.active_start, pair.active_end),
        "gear": (length - pair.active_end, length - pair.active_start),
    }
    pitch_roll = {"pinion": pair.pitch_point_roll, "gear": length - pair.pitch_point_roll}
    compliance, pitch, fraction, dofs = {}, {}, {}, 0
    for name, gear in (("pinion", pair.pinion), ("gear", pair.gear)):
        model = body_model(case, name, "fixed", mesh=meshes[name])
        factor = spla.splu(model.central.stiffness.tocsc())
        fraction[name] = plane_strain_fraction(case.mesh.plane_model, case.gears()[name].face_width, root_chord(gear))
        dofs += model.stiffness.shape[0]
        for flank in FLANKS:
            compliance[name, flank] = flank_compliance(
                model, gear, flank, ranges[name], strip, stations, factor=factor, include=pitch_roll[name]
            )
            pitch[name, flank] = body_pitch_compliance(model, gear, flank, pitch_roll[name], strip, factor)
    slices = spec.slices or (1 if pair.pinion.helix_angle == 0 else 10)
    face = pair.face_width
    axial = (np.arange(slices) + 0.5) * face / slices - face / 2
    relief_flanks = FLANKS if spec.tip_relief_flanks == "both" else (spec.tip_relief_flanks,)
    return ContactSetup(
        pair=pair,
        compliance=compliance,
        slices=axial,
        slice_width=face / slices,
        law=LocalLaw(strip, case.material.youngs_modulus, case.material.poisson_ratio),
        tip_relief=spec.tip_relief,
        tip_relief_length=spec.tip_relief_length or pair.pinion.normal_module,
        tip_relief_flanks=relief_flanks,
        lead_crowning=spec.lead_crowning,
        build_s=time.perf_counter() - start,
        pitch_compliance=pitch,
        specs=case.gears(),
        strain_fraction=fraction,
        full_fe_dofs=dofs,
        flank_element_size=case.mesh.flank_element_size,
    )


def initial_separation(setup: ContactSetup, flank: str, roll, axial) -> np.ndarray:
    """e_i of the setup's micro-geometry (:func:`profile_separation`)."""
    return profile_separation(
        setup.pair,
        setup.tip_relief,
        setup.tip_relief_length,
        setup.tip_relief_flanks,
        setup.lead_crowning,
        flank,
        roll,
        axial,
    )


def profile_separation(
    pair, tip_relief: float, tip_relief_length: float, tip_relief_flanks, lead_crowning: float, flank: str, roll, axial
) -> np.ndarray:
    """e_i: linear tip relief of both gears' tips over ``tip_relief_length`` along the line of
    action (only on the flanks named in ``tip_relief_flanks``) plus parabolic lead crowning
    C_b (2 w / b)^2, at pinion roll distance ``roll`` and axial position ``axial``; outside the
    nominal path the tip corner's rigid separation from the mating flank
    (:meth:`PairGeometry.corner_separation`) plus the relief at the tip (the corner is the
    relieved tip)."""
    kinematic = np.asarray(roll, dtype=float)
    roll = pair.clipped_roll(kinematic)
    gap = lead_crowning * (2 * np.asarray(axial) / pair.face_width) ** 2 + pair.corner_separation(kinematic)
    if tip_relief > 0 and flank in tip_relief_flanks:
        length = tip_relief_length
        pinion_tip = np.clip((roll - (pair.active_end - length)) / length, 0, None)
        gear_tip = np.clip(((pair.active_start + length) - roll) / length, 0, None)
        gap = gap + tip_relief * (pinion_tip + gear_tip)
    return gap + 0 * roll


def _tooth_offset(a: int, b: int, teeth: int) -> int:
    d = (b - a) % teeth
    return d - teeth if d > teeth // 2 else d


def solve_unilateral(compliance, gaps, curvature, width, torque, law: LocalLaw, arm):
    """Loads F >= 0 and pinion rotation theta of one set of contacts (module docstring, with
    each load's lever arm a_i): a_i theta - e_i = sum_j C_ij F_j + delta_c(F_i) for loaded
    pairs, sum a_i F_i = T. Returns (F, theta, tangent torsional stiffness a^T (C + D)^-1 a)."""
    n = len(gaps)
    active = np.ones(n, dtype=bool)
    scale = torque / arm.mean()
    force = np.full(n, scale / n)
    for _ in range(4 * n + 10):
        idx = np.flatnonzero(active)
        f = np.maximum(force[idx], scale * 1e-6)
        theta = 0.0
        for _ in range(60):
            approach, slope = law.approach(f / width[idx], curvature[idx])
            c = compliance[np.ix_(idx, idx)]
            residual = np.append(c @ f + approach + gaps[idx] - arm[idx] * theta, arm[idx] @ f - torque)
            jac = np.zeros((len(idx) + 1, len(idx) + 1))
            jac[:-1, :-1] = c + np.diag(slope / width[idx])
            jac[:-1, -1] = -arm[idx]
            jac[-1, :-1] = arm[idx]
            step = np.linalg.solve(jac, -residual)
            df, dtheta = step[:-1], step[-1]
            shrink = 1.0
            negative = f + df <= 0
            if np.any(negative):  # keep loads positive; a pair heading to zero is dropped below
                shrink = min(1.0, 0.9 * np.min(f[negative] / -df[negative]))
            f, theta = f + shrink * df, theta + shrink * dtheta
            if np.max(np.abs(df)) < 1e-10 * scale and abs(dtheta) < 1e-16 + 1e-10 * abs(theta):
                break
        force = np.zeros(n)
        force[idx] = f
        # drop pairs whose load collapsed, add pairs that penetrate
        weak = idx[f < 1e-6 * scale]
        free = np.flatnonzero(~active)
        penetration = (
            (arm[free] * theta - gaps[free] - compliance[np.ix_(free, idx)] @ f) if len(free) else np.array([])
        )
        if len(weak) and len(idx) > 1:
            active[weak[np.argmin(force[weak])]] = False
            force[weak] = 0.0
            continue
        if len(free) and penetration.max() > 1e-12 * max(abs(arm.mean() * theta), 1e-12):
            active[free[np.argmax(penetration)]] = True
            force[free[np.argmax(penetration)]] = scale * 1e-3
            continue
        a = arm[idx]
        tangent = a @ np.linalg.solve(jac[:-1, :-1], a)
        return force, theta, tangent
    raise RuntimeError("LTCA active set did not settle")


def ltca(setup: ContactSetup, torques, positions=32, flank: str = "drive") -> FlankLTCA:
    """LTCA of one flank at ``positions`` mesh positions (count or array of tau) and torques."""
    if flank not in FLANKS:
        raise NlromInputError(f"flank = {flank!r}: allowed: {', '.join(FLANKS)}")
    tau = np.arange(positions) / positions if np.isscalar(positions) else np.asarray(positions, dtype=float)
    torques = np.atleast_1d(np.asarray(torques, dtype=float))
    if not np.all(np.isfinite(torques) & (torques > 0)):
        raise NlromInputError(f"--torque = {torques.tolist()}: allowed: positive finite values (N m)")
    pair = setup.pair
    cp, cg = setup.compliance["pinion", flank], setup.compliance["gear", flank]
    r_b1 = pair.pinion.base_radius
    scale_p, scale_g = cp.thickness / setup.slice_width, cg.thickness / setup.slice_width
    shape = (len(torques), len(tau))
    points_at = [pair.contact_points(position, flank, setup.slices) for position in tau]
    most = max(len({p.pinion_tooth for p in points}) for points in points_at)
    out = {k: np.full(shape + (most,), np.nan) for k in ("loads", "roll", "pressure")}
    ste, secant, tangent = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    loaded = np.zeros(shape, dtype=int)
    for z, points in enumerate(points_at):
        xi = np.array([p.line_of_action_distance for p in points])
        pinion_roll, gear_roll = pair.load_rolls(xi)
        tooth = np.array([p.pinion_tooth for p in points])
        gear_tooth = np.array([p.gear_tooth for p in points])
        axial = np.array([p.axial_position for p in points])
        n = len(points)
        compliance = np.zeros((n, n))
        for i in range(n):
            same_slice = axial == axial[i]
            for j in np.flatnonzero(same_slice):
                compliance[i, j] = scale_p * cp(
                    _tooth_offset(tooth[j], tooth[i], pair.pinion.teeth), pinion_roll[j], pinion_roll[i]
                ) + scale_g * cg(
                    _tooth_offset(gear_tooth[j], gear_tooth[i], pair.gear.teeth), gear_roll[j], gear_roll[i]
                )
        compliance = 0.5 * (compliance + compliance.T)
        curvature = pair.reduced_radius(xi)
        gaps = initial_separation(setup, flank, xi, axial)
        width = np.full(n, setup.slice_width)
        mid_xi = {
            t: x
            for t, x in zip(
                tooth, xi - axial * math.tan(pair.pinion.base_helix_angle) * np.sign(pair.pinion.helix_angle or 1.0)
            )
        }
        order = sorted(set(tooth.tolist()), key=lambda t: mid_xi[t])
        arm = cp.arm(pinion_roll)
        for l, torque in enumerate(torques):
            force, theta, torsional = solve_unilateral(compliance, gaps, curvature, width, torque, setup.law, arm)
            ste[l, z], tangent[l, z] = r_b1 * theta, torsional / r_b1**2
            secant[l, z] = torque / (r_b1**2 * theta)
            pressure = max_contact_pressure(force / width, curvature, setup.law.youngs_modulus, setup.law.poisson_ratio)
            for k, t in enumerate(order):
                on_tooth = tooth == t
                out["loads"][l, z, k] = force[on_tooth].sum()
                out["roll"][l, z, k] = mid_xi[t]
                out["pressure"][l, z, k] = pressure[on_tooth].max()
            loaded[l, z] = sum(force[tooth == t].sum() > 0 for t in order)
    return FlankLTCA(
        flank=flank,
        positions=tau,
        torques=torques,
        ste=ste,
        secant_stiffness=secant,
        tangent_stiffness=tangent,
        pair_loads=out["loads"],
        pair_roll=out["roll"],
        max_pressure=out["pressure"],
        loaded_pairs=loaded,
    )


def harmonics(curve: np.ndarray, count: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes A_h and sine phases phi_h of a curve sampled at N equal steps of one mesh
    cycle, curve(tau) = mean + sum_h A_h sin(2 pi h tau + phi_h) (the form of [Backside-6DOF]'s k1, k2);
    harmonics up to min(count, N // 2). The series of :mod:`nlrom.stiffness.series`, in its
    sine form."""
    return from_samples(curve, count).sine_form()


@dataclass(frozen=True)
class MeshStiffnessStudy:
    """Drive and coast LTCA of one case (``nlrom stiffness`` prints :meth:`summary`)."""

    drive: FlankLTCA
    coast: FlankLTCA
    iso6336_mesh_stiffness: float  #: ISO 6336-1 method B c_gamma_alpha b, transverse, N/m
    setup_s: float
    solve_s: float
    breakdowns: dict  #: (flank, torque index) -> PitchBreakdown of the pitch-point pair
    plane_model: dict  #: {"model", "strain_fraction": {body: psi}}
    full_fe_dofs: int

    def without_bodies(self, flank: str) -> np.ndarray:
        """(L, N) mesh stiffness with the bodies' torsion inside the root chord taken out:
        1 / (1/k - c_body), c_body = r_b1^2 kappa_p + r_b2^2 kappa_g (:mod:`nlrom.contact.breakdown`).
        The bodies' torsion is a series compliance of the whole mesh (it does not change the
        load sharing), which ISO 6336 and the PEM do not hold; this is the stiffness to set
        beside them."""
        result = getattr(self, flank)
        series = self.breakdowns[flank, 0].body_series_compliance
        return 1.0 / (1.0 / result.secant_stiffness - series)

    def summary(self, harmonic_count: int = 20) -> list[dict]:
        out = []
        for l, torque in enumerate(self.drive.torques):
            entry = {"torque_Nm": float(torque)}
            for result in (self.drive, self.coast):
                k, ste = result.secant_stiffness[l], result.ste[l]
                amplitude, phase = harmonics(k, harmonic_count)
                ste_amplitude, _ = harmonics(ste, harmonic_count)
                entry[result.flank] = {
                    "mean_N_per_m": float(k.mean()),
                    "peak_to_peak_N_per_m": float(np.ptp(k)),
                    "ste_mean_um": float(ste.mean() * 1e6),
                    "ste_peak_to_peak_um": float(np.ptp(ste) * 1e6),
                    "harmonics_N_per_m": amplitude.tolist(),
                    "phases_deg": np.degrees(phase).tolist(),
                    "ste_harmonics_um": (ste_amplitude * 1e6).tolist(),
                    "tangent_mean_N_per_m": float(result.tangent_stiffness[l].mean()),
                    "pairs_in_contact": [int(result.loaded_pairs[l].min()), int(result.loaded_pairs[l].max())],
                    "max_pressure_MPa": float(np.nanmax(result.max_pressure[l]) / 1e6),
                    "body_compliance_m_per_N": self.breakdowns[result.flank, l].body_series_compliance,
                    "mean_without_bodies_N_per_m": float(self.without_bodies(result.flank)[l].mean()),
                }
            entry["iso6336_mesh_stiffness_N_per_m"] = self.iso6336_mesh_stiffness
            entry["compliance_breakdown"] = {f: self.breakdowns[f, l].summary() for f in FLANKS}
            entry["single_pair_stiffness_N_per_m"] = {f: self.breakdowns[f, l].single_pair_stiffness for f in FLANKS}
            entry["single_pair_loads_N"] = [0.5 * self.breakdowns["drive", l].load, self.breakdowns["drive", l].load]
            entry["dim"] = 2
            entry["full_fe_dofs"] = self.full_fe_dofs
            entry["plane_model"] = self.plane_model
            entry["positions"] = len(self.drive.positions)
            entry["setup_s"], entry["solve_s"] = self.setup_s, self.solve_s
            out.append(entry)
        return out


def mesh_stiffness_study(
    case: Case,
    torques=None,
    positions: int | None = None,
    setup: ContactSetup | None = None,
    mesh_dir: Path | str = "meshes",
) -> MeshStiffnessStudy:
    """LTCA of drive and coast flanks at the case's torques and positions (or those given)."""
    from nlrom.stiffness.iso6336 import iso6336_mesh_stiffness

    torques = list(study_torques(case, torques, purpose="table"))
    positions = case.rom.positions_per_mesh if positions is None else positions
    if positions < 2:
        raise NlromInputError(f"--positions = {positions}: allowed: at least 2")
    setup = setup or contact_setup(case, mesh_dir=mesh_dir)
    start = time.perf_counter()
    drive, coast = (ltca(setup, torques, positions, flank) for flank in FLANKS)
    iso = iso6336_mesh_stiffness(case, setup.pair)["transverse_N_per_m"]
    breakdowns = {(f, l): pitch_breakdown(setup, f, t) for f in FLANKS for l, t in enumerate(torques)}
    return MeshStiffnessStudy(
        drive=drive,
        coast=coast,
        iso6336_mesh_stiffness=iso,
        setup_s=setup.build_s,
        solve_s=time.perf_counter() - start,
        breakdowns=breakdowns,
        plane_model={"model": case.mesh.plane_model, "strain_fraction": setup.strain_fraction},
        full_fe_dofs=setup.full_fe_dofs,
    )
