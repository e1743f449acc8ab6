"""The mesh stiffness study of a case (``nlrom stiffness``): the LTCA of both flanks at its
torques and positions (:func:`nlrom.contact.ltca.ltca`), the pitch-point compliance breakdown
(2D, :mod:`nlrom.contact.breakdown`), the 3D single-pair stiffness and contact masters per line
(:mod:`nlrom.contact.face_groups`) and ISO 6336's c_gamma_alpha beside them. It stands above the
three modules it gathers, so none of them imports another back.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nlrom.case import Case, study_torques
from nlrom.errors import NlromInputError
from nlrom.contact.breakdown import pitch_breakdown
from nlrom.contact.face_groups import check_masters_given, masters_per_contact_line
from nlrom.contact.ltca import ContactSetup, FlankLTCA, contact_setup, harmonics, ltca
from nlrom.contact.unilateral import solve_unilateral
from nlrom.geometry.pair import FLANKS


@dataclass(frozen=True)
class MeshStiffnessStudy:
    """Drive and coast LTCA of one case (``nlrom stiffness`` prints :meth:`summary`)."""

    drive: FlankLTCA
    coast: FlankLTCA
    iso6336_mesh_stiffness: float  #: ISO 6336-1 method B c_gamma_alpha b, transverse, N/m
    setup_s: float
    solve_s: float
    breakdowns: dict  #: 2D: (flank, torque index) -> PitchBreakdown of the pitch-point pair (3D: empty)
    plane_model: dict  #: {"model", "strain_fraction": {body: psi}}
    full_fe_dofs: int
    single_pair: dict  #: (flank, torque index) -> (single-pair stiffness N/m, pair load N) at the pitch point
    dim: int = 2
    contact_masters: dict | None = None  #: 3D: :func:`nlrom.contact.face_groups.masters_per_contact_line`

    def without_bodies(self, flank: str) -> np.ndarray:
        """(L, N) mesh stiffness with the bodies' torsion inside the root chord taken out:
        1 / (1/k - c_body), c_body = r_b1^2 kappa_p + r_b2^2 kappa_g (:mod:`nlrom.contact.breakdown`).
        The bodies' torsion is a series compliance of the whole mesh (it does not change the
        load sharing), which ISO 6336 and the PEM do not hold; this is the stiffness to set
        beside them."""
        result = getattr(self, flank)
        if not self.breakdowns:
            return np.full_like(result.secant_stiffness, np.nan)  # 3D: the bodies are not decomposed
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
                    "tilt_stiffness_mean_N_m_per_rad": float(result.tilt_stiffness[l].mean()),
                    "pairs_in_contact": [int(result.loaded_pairs[l].min()), int(result.loaded_pairs[l].max())],
                    "max_pressure_MPa": float(np.nanmax(result.max_pressure[l]) / 1e6),
                }
                if self.breakdowns:
                    entry[result.flank]["body_compliance_m_per_N"] = self.breakdowns[
                        result.flank, l
                    ].body_series_compliance
                    entry[result.flank]["mean_without_bodies_N_per_m"] = float(
                        self.without_bodies(result.flank)[l].mean()
                    )
                if result.face_load is not None:
                    entry[result.flank].update(face_summary(result, l))
            entry["iso6336_mesh_stiffness_N_per_m"] = self.iso6336_mesh_stiffness
            if self.breakdowns:
                entry["compliance_breakdown"] = {f: self.breakdowns[f, l].summary() for f in FLANKS}
            entry["single_pair_stiffness_N_per_m"] = {f: self.single_pair[f, l][0] for f in FLANKS}
            load = self.single_pair["drive", l][1]
            entry["single_pair_loads_N"] = [0.5 * load, load]
            entry["dim"] = self.dim
            if self.contact_masters:
                entry["contact_masters_per_line"] = self.contact_masters["per_line"]
                for key in ("ste_error_pct", "tilt_error_pct"):
                    entry[f"contact_masters_{key}"] = {str(k): v for k, v in self.contact_masters[key].items()}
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
    progress=None,
) -> MeshStiffnessStudy:
    """LTCA of drive and coast flanks at the case's torques and positions (or those given);
    ``progress`` as in :func:`contact_setup`."""
    from nlrom.stiffness.iso6336 import iso6336_mesh_stiffness

    check_masters_given(case)
    torques = list(study_torques(case, torques, purpose="table"))
    positions = case.rom.positions_per_mesh if positions is None else positions
    if positions < 2:
        raise NlromInputError(f"--positions = {positions}: allowed: at least 2")
    setup = setup or contact_setup(case, mesh_dir=mesh_dir, progress=progress)
    start = time.perf_counter()
    drive, coast = (ltca(setup, torques, positions, flank) for flank in FLANKS)
    iso = iso6336_mesh_stiffness(case, setup.pair)["transverse_N_per_m"]
    if setup.dim == 2:
        breakdowns = {(f, l): pitch_breakdown(setup, f, t) for f in FLANKS for l, t in enumerate(torques)}
        single = {key: (b.single_pair_stiffness, b.load) for key, b in breakdowns.items()}
        plane = {"model": case.mesh.plane_model, "strain_fraction": setup.strain_fraction}
        masters = None
    else:
        breakdowns, plane = {}, {"model": "3D tet10", "strain_fraction": {}}
        single = {(f, l): face_single_pair_stiffness(setup, f, t) for f in FLANKS for l, t in enumerate(torques)}
        masters = masters_per_contact_line(setup, torques, min(positions, 8), given=case.rom.contact_masters_per_line)
    return MeshStiffnessStudy(
        drive=drive,
        coast=coast,
        iso6336_mesh_stiffness=iso,
        setup_s=setup.build_s,
        solve_s=time.perf_counter() - start,
        breakdowns=breakdowns,
        plane_model=plane,
        full_fe_dofs=setup.full_fe_dofs,
        single_pair=single,
        dim=setup.dim,
        contact_masters=masters,
    )


def face_single_pair_stiffness(setup: ContactSetup, flank: str, torque: float) -> tuple[float, float]:
    """3D: the pitch-point pair alone on perfect flanks, its loads free across the face strips
    (the local law per strip), F = T / a: single-pair stiffness (F - F/2) / (delta(F) - delta(F/2)),
    the 2D breakdown's definition. Returns (stiffness, F)."""
    pair = setup.pair
    length = pair.line_of_action_length
    xi = pair.pitch_point_roll
    axial = setup.slices
    cp, cg = setup.compliance["pinion", flank], setup.compliance["gear", flank]
    zero = np.zeros(len(axial), dtype=int)
    matrix = cp.point_matrix(zero, np.full(len(axial), xi), axial, pair.pinion.teeth) + cg.point_matrix(
        zero, np.full(len(axial), length - xi), axial, pair.gear.teeth
    )
    matrix = 0.5 * (matrix + matrix.T)
    arm = float(np.mean(cp.point_arm(np.full(len(axial), xi), axial)))
    widths = setup.point_width(axial)
    radius = np.full(len(axial), xi * (length - xi) / length)

    def approach(force):
        _, value, _ = solve_unilateral(
            matrix, np.zeros(len(axial)), radius, widths, force, setup.law, np.ones(len(axial))
        )
        return value

    load = torque / arm
    return float(0.5 * load / (approach(load) - approach(0.5 * load))), float(load)


def face_summary(result: FlankLTCA, l: int) -> dict:
    """The load distribution across the face at torque index ``l`` (3D): strip centres, the load
    per width of every pair at every position, the face load factor (largest max / mean load per
    width of the most loaded pair over the cycle, the ISO 6336 K_H_beta's ratio) and the smallest
    loaded share of the face of that pair."""
    edges = result.strips
    widths = np.diff(edges)
    face = widths.sum()
    q = result.face_load[l]  # (N, P, S)
    factor, loaded_share = [], []
    for z in range(q.shape[0]):
        k = int(np.nanargmax(result.pair_loads[l, z]))
        mean = result.pair_loads[l, z, k] / face
        factor.append(np.nanmax(q[z, k]) / mean)
        loaded_share.append(widths[q[z, k] > 1e-9 * np.nanmax(q[z, k])].sum() / face)
    return {
        "face_strips_mm": (0.5 * (edges[:-1] + edges[1:]) * 1e3).tolist(),
        "face_load_factor": float(max(factor)),
        "loaded_face_share_min": float(min(loaded_share)),
        "face_pair_roll_mm": _nan_to_none(result.pair_roll[l] * 1e3),
        "face_load_N_per_mm": _nan_to_none(q / 1e3),
    }


def _nan_to_none(values: np.ndarray) -> list:
    return [_nan_to_none(v) for v in values] if values.ndim else (None if np.isnan(values) else float(values))
