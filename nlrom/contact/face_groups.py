"""How many contact masters a 3D contact line needs: the LTCA with its face strips grouped.

A Craig-Bampton ROM reproduces static loads at its masters exactly (its span holds the
attachment modes), so a ROM whose contact line has n masters, each the strip-weighted normal
displacement of a group of adjacent face strips with a spring on the group's load per width,
has as its static solution the LTCA whose face is cut into those n groups. Grouping strips
s in group g with weights w_s / W_g (a uniform load per width over the group; the same weights
measure its mean displacement) gives the group compliance

    C_gh = sum_{s in g, t in h} (w_s / W_g) (w_t / W_h) C_st,

and the lever arms the same weighted means. The rule: the fewest groups (a divisor of the S
strips, so that groups are equal runs of strips) whose static transmission error is within
``tolerance`` of the all-strips LTCA at every position, torque and flank of the case's
micro-geometry. An aligned, uncrowned solid pair needs one master per line; crowning and
misalignment need more (tests/test_contact_3d.py).
"""

from __future__ import annotations

import dataclasses

import numpy as np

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


def masters_per_contact_line(setup, torques, positions: int = 8, tolerance: float = 0.01) -> dict:
    """The rule (module docstring): ``{"per_line": n, "ste_error_pct": {groups: largest |STE_n /
    STE_S - 1| in %}}`` over the divisors of S tried in ascending order up to the first within
    ``tolerance``."""
    from nlrom.contact.ltca import ltca

    count = len(setup.strip_edges) - 1
    reference = {f: ltca(setup, torques, positions, f).ste for f in FLANKS}
    errors = {}
    for groups in (n for n in range(1, count + 1) if count % n == 0):
        grouped = group_strips(setup, groups) if groups < count else setup
        errors[groups] = 100 * max(
            float(np.abs(ltca(grouped, torques, positions, f).ste / reference[f] - 1).max()) for f in FLANKS
        )
        if errors[groups] <= 100 * tolerance:
            return {"per_line": groups, "ste_error_pct": errors}
    raise AssertionError("all strips reproduce the LTCA by construction")
