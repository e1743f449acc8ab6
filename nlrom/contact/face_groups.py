"""How many contact masters a 3D contact line needs: the LTCA with its face strips grouped.

A Craig-Bampton ROM reproduces static loads at its masters exactly (its span holds the
attachment modes), so a ROM whose contact line has n masters, each the strip-weighted normal
displacement of a group of adjacent face strips with a spring on the group's load per width,
has as its static solution the LTCA whose face is cut into those n groups. Grouping strips
s in group g with weights w_s / W_g (a uniform load per width over the group; the same weights
measure its mean displacement) gives the group compliance

    C_gh = sum_{s in g, t in h} (w_s / W_g) (w_t / W_h) C_st,

and the lever arms the same weighted means.

A contact line must also resist the tilt of a rim about the radius through the mesh: its mesh
tilt stiffness k_psi (:func:`nlrom.contact.ltca.tilt_stiffness`, the moment sum z_i F_i per unit
tilt with the torque held). One master per line is a point across the face and has none; G
equal groups of a uniform line hold (1 - 1 / G^2) of it (centres at the run midpoints). A
coupled mode with a share phi of its strain energy in the mesh tilt has its eigenvalue lowered
by at most phi eps by a tilt stiffness eps too low (Rayleigh quotient; its frequency by
phi eps / 2), so ``tilt_tolerance`` = 10 % bounds that at 5 % for a mode all in the mesh tilt.

The rule: the fewest groups (a divisor of the S strips, so that groups are equal runs of
strips) whose static transmission error is within ``tolerance`` of the all-strips LTCA at every
position, torque and flank of the case's micro-geometry, and whose mesh tilt stiffness is
within ``tilt_tolerance`` of the all-strips one (relative to its largest value over the cycle,
per torque and flank). The static part alone gives one master per line for an aligned,
uncrowned solid pair, more for crowning and misalignment (tests/test_contact_3d.py); the tilt
part asks at least two in 3D.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from nlrom.errors import NlromInputError
from nlrom.determinism import at_most
from nlrom.contact.compliance3d import FaceFlankCompliance
from nlrom.geometry.pair import FLANKS


def strip_group_weights(edges: np.ndarray, groups: int) -> np.ndarray:
    """(S, groups) weights w_s / W_g of the S strips between ``edges`` in ``groups`` equal runs."""
    count = len(edges) - 1
    if groups < 1 or count % groups:
        raise ValueError(f"groups = {groups}: allowed: a divisor of the {count} face strips")
    size, widths = count // groups, np.diff(edges)
    weights = np.zeros((count, groups))
    for g in range(groups):
        run = slice(g * size, (g + 1) * size)
        weights[run, g] = widths[run] / widths[run].sum()
    return weights


def group_strips(setup, groups: int):
    """The 3D setup with its S face strips merged into ``groups`` equal runs (S % groups == 0)."""
    if setup.dim != 3:
        raise ValueError("group_strips: allowed: a 3D setup")
    edges = setup.strip_edges
    weights = strip_group_weights(edges, groups)
    group_edges = edges[:: weights.shape[0] // groups]
    compliance = {
        key: FaceFlankCompliance(
            body=c.body,
            flank=c.flank,
            stations=c.stations,
            strips=group_edges,
            offsets=c.offsets,
            table=np.einsum("kasbt,sg,th->kagbh", c.table, weights, weights),
            moment_arm=c.moment_arm @ weights,
            strip_half_width=c.strip_half_width,
            dofs=c.dofs,
            solver=c.solver,
        )
        for key, c in setup.compliance.items()
    }
    return dataclasses.replace(
        setup, compliance=compliance, strip_edges=group_edges, slices=0.5 * (group_edges[:-1] + group_edges[1:])
    )


#: mesh tilt stiffness a grouping may miss, relative to all face strips (module docstring)
TILT_TOLERANCE = 0.10


def masters_per_contact_line(
    setup, torques, positions: int = 8, tolerance: float = 0.01, tilt_tolerance: float = TILT_TOLERANCE, given=0
) -> dict:
    """The rule (module docstring): ``{"per_line": n, "ste_error_pct": {groups: largest |STE_n /
    STE_S - 1| in %}, "tilt_error_pct": {groups: largest |k_psi,n - k_psi,S| / max k_psi,S in
    %}}`` over the divisors of S tried in ascending order up to the first within both
    tolerances; ``given`` > 0 (``[rom] contact_masters_per_line``): that many, with its errors."""
    from nlrom.contact.ltca import ltca

    count = len(setup.strip_edges) - 1
    divisors = _divisors(count)
    if given and given not in divisors:
        raise NlromInputError(_given_error(given, count, divisors))
    reference = {f: ltca(setup, torques, positions, f) for f in FLANKS}
    errors, tilt_errors = {}, {}
    for groups in [given] if given else divisors:
        grouped = [ltca(group_strips(setup, groups), torques, positions, f) if groups < count else reference[f]
                   for f in FLANKS]  # fmt: skip
        errors[groups] = 100 * max(float(np.abs(g.ste / reference[f].ste - 1).max()) for g, f in zip(grouped, FLANKS))
        tilt_errors[groups] = 100 * max(  # per torque, relative to the largest k_psi over the cycle
            float((np.abs(g.tilt_stiffness - r.tilt_stiffness).max(axis=1) / r.tilt_stiffness.max(axis=1)).max())
            for g, r in zip(grouped, (reference[f] for f in FLANKS))
        )
        within = at_most(errors[groups], 100 * tolerance) and at_most(tilt_errors[groups], 100 * tilt_tolerance)
        if given or within:
            return {"per_line": groups, "ste_error_pct": errors, "tilt_error_pct": tilt_errors}
    raise AssertionError("all strips reproduce the LTCA by construction")


def _divisors(count: int) -> list[int]:
    """The group counts that cut ``count`` strips into equal runs."""
    return [n for n in range(1, count + 1) if count % n == 0]


def _given_error(given: int, count: int, divisors) -> str:
    return (
        f"[rom] contact_masters_per_line = {given}: allowed: 0 (the rule) or a divisor of the {count} face "
        f"strips: {', '.join(map(str, divisors))}"
    )


def check_masters_given(case) -> None:
    """``[rom] contact_masters_per_line`` refused before any work where it cannot apply: in 2D
    (one master per line) anything but 0 or 1, in 3D anything but 0 or a divisor of the face
    strips (:func:`nlrom.contact.compliance3d.face_strips`)."""
    given = case.rom.contact_masters_per_line
    if not given:
        return
    if case.mesh.dim == 2:
        if given != 1:
            raise NlromInputError(
                f"{case.path}: [rom] contact_masters_per_line = {given}: a 2D contact line has one master; "
                "allowed with [mesh] dim = 2: 0 or 1 (or [mesh] dim = 3)"
            )
        return
    from nlrom.contact.compliance3d import face_strips

    count = len(face_strips(case)) - 1
    divisors = _divisors(count)
    if given not in divisors:
        raise NlromInputError(f"{case.path}: " + _given_error(given, count, divisors))
