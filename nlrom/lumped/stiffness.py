"""Mesh stiffness of the lumped helical models: the case's source (``[lumped]
stiffness_source``) as a :class:`nlrom.stiffness.series.MeshStiffness` for drive and back side,
and the back side of symmetric teeth placed by the coast geometry. The sources themselves are
in :mod:`nlrom.stiffness` (ISO 6336 with the GVSB shape, the potential energy method) and
:mod:`nlrom.contact.ltca` (the FE LTCA).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nlrom.case import SCHEMA, Case, study_torques
from nlrom.errors import NlromInputError
from nlrom.stiffness.iso6336 import iso6336_gvsb_stiffness
from nlrom.stiffness.series import (
    DEFAULT_HARMONICS,
    MeshStiffness,
    from_samples,
    from_sine_series,
    reversed_and_shifted,
)

#: the sources the case schema offers (``[lumped] stiffness_source``): one list, the schema's
IMPLEMENTED_SOURCES = next(k.choices for k in SCHEMA["lumped"] if k.name == "stiffness_source")
FE_LTCA_POSITIONS = 64


def mesh_stiffness_from_case(case: Case, pair=None) -> tuple[MeshStiffness, MeshStiffness]:
    """(drive k1, back k2) from the case's ``[lumped] stiffness_source``.

    * ``fourier``: k1 from ``mesh_stiffness_mean_N_per_m`` / ``_harmonics_`` / ``_phases_deg``;
      k2 from the ``backside_*`` keys, or k2 = k1 when ``backside_stiffness_mean_N_per_m`` is
      absent ([Backside-6DOF]'s Model B).
    * ``iso6336``: ISO 6336-1 method B mean with the GVSB shape, k2 = k1.
    * ``pem``: potential energy method by slicing on the real teeth (:mod:`nlrom.stiffness.pem`),
      k2 = k1 (symmetric teeth, back side in phase: Model B).
    * ``fe_ltca``: the FE loaded tooth contact analysis of the same gears (:func:`fe_ltca_stiffness`),
      drive k1 and coast k2 from their own LTCA: the back side with its real phase and shape.
    * ``ltca_fit``: [Du2020]'s load-dependent fit of the FE LTCA (:func:`ltca_fit_stiffness`).
    """
    lumped = case.lumped
    source = lumped.stiffness_source
    where = f"{case.path}: [lumped]"
    if source == "fourier":
        if lumped.mesh_stiffness_mean is None:
            raise NlromInputError(
                f"{where} mesh_stiffness_mean_N_per_m: missing; required for stiffness_source = 'fourier'"
            )
        drive = from_sine_series(
            lumped.mesh_stiffness_mean, lumped.mesh_stiffness_harmonics, lumped.mesh_stiffness_phases, "fourier (case)"
        )
        if lumped.backside_stiffness_mean is None:
            return drive, drive
        back = from_sine_series(
            lumped.backside_stiffness_mean,
            lumped.backside_stiffness_harmonics,
            lumped.backside_stiffness_phases,
            "fourier back side (case)",
        )
        return drive, back
    if source == "iso6336":
        drive = iso6336_gvsb_stiffness(case, pair)
        return drive, drive
    if source == "pem":
        from nlrom.stiffness.pem import pem_stiffness

        return pem_stiffness(case, pair)
    if source == "fe_ltca":
        return fe_ltca_stiffness(case)
    if source == "ltca_fit":
        return ltca_fit_stiffness(case)
    raise NlromInputError(
        f"{where} stiffness_source = {source!r}: not available in the lumped models yet; "
        f"allowed: one of {', '.join(repr(s) for s in IMPLEMENTED_SOURCES)}"
    )


def fe_ltca_stiffness(
    case: Case, torque: float | None = None, harmonics: int = DEFAULT_HARMONICS
) -> tuple[MeshStiffness, MeshStiffness]:
    """(k1, k2) from the FE LTCA (:func:`nlrom.contact.study.mesh_stiffness_study`) at the run
    torque (default: :func:`nlrom.case.study_torques` for a run), secant F / STE
    of the drive and coast flanks over one mesh cycle (tau = phi / 2 pi, tau = 0 where drive pair
    0 enters contact), turned from the transverse line of action to the tooth normal by
    1 / cos^2(beta_b) as for ISO 6336 above."""
    from nlrom.contact.study import mesh_stiffness_study
    from nlrom.geometry import pair_geometry

    (torque,) = study_torques(case, torque, purpose="run")
    study = mesh_stiffness_study(case, [torque], FE_LTCA_POSITIONS)
    to_normal = 1.0 / math.cos(pair_geometry(case).pinion.base_helix_angle) ** 2
    drive = from_samples(study.drive.secant_stiffness[0] * to_normal, harmonics, f"FE LTCA drive, {torque:g} N m")
    coast = from_samples(study.coast.secant_stiffness[0] * to_normal, harmonics, f"FE LTCA coast, {torque:g} N m")
    return drive, coast


@dataclass(frozen=True)
class LoadFit:
    """[Du2020]'s fit Z_j(P) = c1 + c2 P + c3 P^(2/3) of the STE at each mesh position j."""

    loads: np.ndarray  #: (L,) transverse mesh loads P = T / r_b1 of the LTCA, N
    coefficients: np.ndarray  #: (2 flanks, N positions, 3)

    def ste(self, load: float) -> np.ndarray:
        """(2, N) Z(P) of drive and coast flanks."""
        return self.coefficients @ np.array([1.0, load, load ** (2.0 / 3.0)])


def ltca_load_fit(case: Case, positions: int = FE_LTCA_POSITIONS) -> LoadFit:
    """Fit Z_j(P) ([Du2020]) by least squares to the FE LTCA at the stiffness-table torques
    (:func:`nlrom.case.study_torques`; at least three loads) for the drive and the coast flanks."""
    from nlrom.contact.study import mesh_stiffness_study
    from nlrom.geometry import pair_geometry

    torques = sorted(study_torques(case, purpose="table"))
    if len(torques) < 3:
        raise NlromInputError(
            f"{case.path}: LTCA torques {torques} N m: stiffness_source = 'ltca_fit' needs at "
            "least three loads for the fit c1 + c2 P + c3 P^(2/3); allowed: three or more "
            "[contact] torques_Nm"
        )
    study = mesh_stiffness_study(case, torques, positions)
    loads = np.array(torques) / pair_geometry(case).pinion.base_radius
    basis = np.column_stack([np.ones_like(loads), loads, loads ** (2.0 / 3.0)])
    coefficients = np.stack(
        [np.linalg.lstsq(basis, flank.ste, rcond=None)[0].T for flank in (study.drive, study.coast)]
    )
    return LoadFit(loads=loads, coefficients=coefficients)


def ltca_fit_stiffness(
    case: Case, torque: float | None = None, harmonics: int = DEFAULT_HARMONICS
) -> tuple[MeshStiffness, MeshStiffness]:
    """(k1, k2) = P / Z(P) at the run torque from [Du2020]'s load fit of the FE LTCA, turned to
    the tooth normal by 1 / cos^2(beta_b); the fit gives the stiffness at any load from a few
    LTCA runs."""
    from nlrom.geometry import pair_geometry

    pair = pair_geometry(case)
    (torque,) = study_torques(case, torque, purpose="run")
    load = torque / pair.pinion.base_radius
    drive_ste, coast_ste = ltca_load_fit(case).ste(load)
    to_normal = 1.0 / math.cos(pair.pinion.base_helix_angle) ** 2
    return (
        from_samples(load / drive_ste * to_normal, harmonics, f"LTCA fit drive, {torque:g} N m"),
        from_samples(load / coast_ste * to_normal, harmonics, f"LTCA fit coast, {torque:g} N m"),
    )


def coast_phase_offset(pair) -> float:
    """delta such that the back-side (coast) contact pattern at mesh phase phi is the drive
    pattern at delta - phi (rad).

    The drive pairs sit at xi_A + (tau + n) p_bt on the drive line of action; the coast pairs,
    on the mirror line, move the other way (xi decreases as the pinion turns on), starting from
    xi_c0 at tau = 0 (:meth:`PairGeometry.contact_points` with ``flank='coast'``). With
    symmetric teeth a pair's compliance depends on xi only, so the coast pattern at tau is the
    drive pattern at u = (xi_c0 - xi_A) / p_bt - tau, i.e. delta = 2 pi frac((xi_c0 - xi_A) / p_bt)."""
    points = pair.contact_points(0.0, "coast")
    if not points:
        raise NlromInputError("no coast-flank contact at mesh position 0: cannot place the back-side stiffness")
    u = (points[0].line_of_action_distance - pair.active_start) / pair.base_pitch
    return 2 * math.pi * (u % 1.0)


def coast_geometry_back_side(drive: MeshStiffness, pair) -> MeshStiffness:
    """Model A back side of symmetric teeth: the drive-side shape run backwards and placed by
    the coast-flank geometry (:func:`coast_phase_offset`). Same mean and harmonic magnitudes
    as k1, different phases: the distinct k2(t) of [Backside-6DOF] for gears without flank-specific
    micro-geometry."""
    delta = coast_phase_offset(pair)
    return reversed_and_shifted(
        drive, delta, drive.source + f" back side reversed, offset {math.degrees(delta):.1f} deg"
    )
