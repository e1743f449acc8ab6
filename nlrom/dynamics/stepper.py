"""Newmark stepper of the NL-ROM (numba): fixed angular increments, contact loss, vibro-impact.

Average acceleration Newmark (beta = 1/4, gamma = 1/2; Newmark 1959, [Bruzzone-NLROM] eq. 3) in the
modal coordinates eta of the current mesh position (:mod:`nlrom.dynamics.operators`), with
the predictors u* = u + h v + (1/2 - beta) h^2 a and v* = v + (1 - gamma) h a. Modes up to
the resolved frequency keep their inertia; those above are quasi-static (lambda x + c x' = f -
contact, x' the backward difference over the step: Kelvin-Voigt; c = 0 unless the run keeps
their damping), so their static flexibility stays and their unresolved ringing does not. Each step
solves for the dynamic modes' end accelerations and the quasi-static modes' end displacements
(:func:`_trial`): a diagonal matrix plus the closed contacts' springs k_s U_s U_s^T and each
flank's mesh dashpot on the DTE rate, a low-rank update. The step is solved in its few columns
(springs and dashpots): the n-sized work (predictors, the columns' Gram matrix H) is done once per
trial step (:func:`_free_step`), the Newton and contact-loss iterations solve the columns' forces
from (I + diag(kappa) H) F = -kappa o (p + g_0) alone (:func:`_solve_columns`; the Schur
complement of the Newmark matrix, the Woodbury identity's small matrix), and the end state follows
once (:func:`_end_motion`), so no matrix is refactorised per step. Where a nearly free
quasi-static mode makes the columns' round-off exceed a thousandth of the law tolerance, one step
of iterative refinement on the state keeps it at the level of a direct solve (the modal
stiffnesses span 13 decades).

Contact springs: each closed contact carries the local contact law at its instantaneous
compression, F_s(delta_s) (:func:`nlrom.contact.local.law_force`: the Hertzian approach over
the FE strip load, delta = B F (Lambda - ln(F) / 2)), not a spring fixed at the static load, so
that a face strip or a pair the static solution leaves unloaded, or one loaded far above it,
meets its true stiffness. Each step is Newton's method on the laws, every iteration the linear
step above with each closed law replaced by its tangent spring (:func:`nlrom.contact.local.law_linearisation`), started at
the predicted compressions; a step takes one or two iterations (the law is smooth, the
predictor second order; on hcr_spur_3d the forces' ringing at the band's top leaves the
predicted forces 0.2-1 % off, so most steps take two), each in the step's columns alone. At the static load the law gives the static solution exactly (the LTCA's
STE); small vibrations about it see the law's tangent, stiffer than its secant.

Time steps: each mesh position is crossed in ``substeps`` equal pinion-angle increments
(dt = dtheta / Omega(t)), so that the contact dynamics is resolved however coarse the position
grid. The contact geometry moves continuously: within position z the slot vector and
the law's constant Lambda go linearly from position z's values to those of the same tooth pair at z + 1,
expressed in z's coordinates (U_next = T_z^T U_{z+1}, T_z the displacement transfer), so the
compression of a pair is continuous across the transfer instead of jumping by the
discretisation of the contact path.

Contact loss ([Bruzzone-NLROM] Fig. 2): a closed contact whose spring turns tensile (delta_s < 0) is
opened and the step repeated until only compressed springs remain. Vibro-impact ([Bruzzone-NLROM] eq.
5, generalised): an open contact that closes within a step is located in time (regula falsi on
its compression), the step is split there, and at the closing instant the impulse
J = (1 + e) v^- / (U_d . U_d) along U_d, the slot vector on the modes with inertia
(U_d . U_d = 1/m_p + 1/m_g, the two bodies' effective masses at the pair over the resolved band), turns its
approach velocity v^- into -e v^- and keeps the momentum of the two bodies; the spring then
starts unloaded, so the impact dissipates exactly (1 - e^2) m_r v^-^2 / 2 and adds nothing.
A tooth pair that enters the mesh (a new slot at the next position) starts closed where it is
compressed, as in the static LTCA.

After the last substep of a position the displacements and velocities move to the next
position's basis by the modal transfers (the last one of the mesh cycle re-indexes the teeth),
each pair keeps its contact state, and the accelerations are recomputed from the equation of
motion there (modal mass = identity).

``run_steps`` is a numba kernel (:mod:`nlrom.engine`) on four named tuples: the operators
(:class:`KernelOperators`), the steps and settings (:class:`Steps`), the state
(:class:`StepperState`, advanced in place) and the records (:class:`Records`). Each step is
:func:`_advance` (trial steps :func:`_trial` split at closing contacts, :func:`_closing_contact`,
:func:`_locate_impact`, :func:`_impulse`), then :func:`_engagement` and, after a position's last
substep, :func:`_next_position`; their inputs are the named tuples :class:`ModalSystem`,
:class:`Contacts`, :class:`Motion` and :class:`Trial`.
``integrate(..., engine="python")`` runs its plain Python/numpy twin with the full Newmark
matrix assembled and solved every step (:func:`_dense_columns`): the reference the tests compare with.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from nlrom.bracketing import illinois_step
from nlrom.contact.local import law_compression, law_force, law_linearisation
from nlrom.engine import kernel, select

BETA, GAMMA = 0.25, 0.5
LOCATE_ITERATIONS = 30  #: Illinois iterations to locate a closing instant
LOCATE_TOLERANCE = 1e-6  #: relative compression left at the located instant
NEWTON_ITERATIONS = 30  #: linearisations of the spring laws per step (2 to 4 where the contact set changes)
LAW_TOLERANCE = 1e-7  #: spring-law force error accepted per step, relative to the largest linearisation load
EPSILON = float(np.finfo(float).eps)
REFINE_ROUND_OFF = 8.0  #: round-off of a step's column equations: this many eps times their terms' size
REFINE_FRACTION = 1e-3  #: refine a step's column forces where their round-off exceeds this part of the law tolerance


class KernelOperators(NamedTuple):
    """The arrays of :class:`nlrom.dynamics.operators.StepperOperators` that :func:`run_steps`
    reads (same names and meaning), one row per mesh position; the slot vectors as (N, S2, n),
    each slot's vector contiguous."""

    eigenvalues: np.ndarray
    modal_damping: np.ndarray
    dynamic_modes: np.ndarray
    slot_vectors: np.ndarray
    slot_vectors_next: np.ndarray
    slot_law_compliance: np.ndarray
    slot_law_log: np.ndarray
    slot_law_log_next: np.ndarray
    slot_linear_load: np.ndarray
    slot_linear_load_next: np.ndarray
    slot_damping: np.ndarray
    slot_damping_next: np.ndarray
    slot_gap: np.ndarray
    slot_gap_next: np.ndarray
    slot_exists: np.ndarray
    slot_next: np.ndarray
    slot_entering: np.ndarray
    slot_loaded: np.ndarray
    brake: np.ndarray
    inertia_pinion: np.ndarray
    inertia_gear: np.ndarray
    transfer: np.ndarray  #: (N, K, K) the velocity transfers' block on the leading K modes (:func:`_velocity_block`)
    transfer_displacement: np.ndarray
    dte_row: np.ndarray
    gear_ratio: float
    shaft_rows: np.ndarray  #: (N, D, n) the drive-line shafts' twists (D = 0 without a drive-line)
    shaft_damping: np.ndarray  #: (D,) their dashpots

    _SLOT_ROWS = ("slot_vectors", "slot_vectors_next")

    @classmethod
    def of(cls, ops) -> "KernelOperators":
        derived = {name: np.ascontiguousarray(getattr(ops, name).transpose(0, 2, 1)) for name in cls._SLOT_ROWS}
        derived["transfer"] = _velocity_block(ops.transfer, ops.dynamic_modes)
        return cls(*(derived[name] if name in derived else getattr(ops, name) for name in cls._fields))


def _velocity_block(transfer, dynamic) -> np.ndarray:
    """The velocity transfers' leading K x K block (K the most dynamic modes of any position),
    contiguous, where the dynamic modes lead every position (sorted eigenvalues: they do); else
    the transfers whole. The velocity lives on the dynamic modes, so the block gives the same
    product at a third of the memory traffic: on hcr_spur_3d the 32 transfers (9 MB) do not stay in
    the cache, and at 6 steps per position their products cost as much as the steps."""
    counts = dynamic.sum(axis=1).astype(int)
    if not all(np.all(d[:k] == 1.0) and np.all(d[k:] == 0.0) for d, k in zip(dynamic, counts)):
        return transfer
    k = int(counts.max())
    return np.ascontiguousarray(transfer[:, :k, :k])


class Steps(NamedTuple):
    """The steps of one :func:`run_steps` call and the run's settings (:func:`integrate`)."""

    first: int  #: global index of the first step
    dt: np.ndarray  #: (steps,) step lengths (s)
    alpha_pinion: np.ndarray  #: (steps,) pinion angular acceleration (rad/s^2)
    brake_torque: np.ndarray  #: (steps,) gear brake torque (N m)
    substeps: int  #: steps per mesh position
    stride: int  #: steps per record
    restitution: float
    advance: bool  #: False: position 0, fixed geometry, no transfers
    unilateral: bool  #: False: every drive pair a spring, also in tension
    force_tolerance: float  #: N: the spring law's linearisation error accepted at the end of a step


class StepperState(NamedTuple):
    """Modal displacements, velocities, accelerations and the closed flags of the slots; the
    kernel advances the arrays in place."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    active: np.ndarray
    engaged: np.ndarray  #: pairs that have been in contact since they entered the mesh

    @classmethod
    def at_rest(cls, u, active) -> "StepperState":
        """At displacements ``u`` with no velocity and acceleration; the closed pairs engaged."""
        return cls(u, np.zeros_like(u), np.zeros_like(u), active, active.copy())

    def copy(self) -> "StepperState":
        return StepperState(*(x.copy() for x in self))


class Records(NamedTuple):
    """Output of :func:`run_steps`, one row per record (``stride`` steps)."""

    dte: np.ndarray  #: (rows,)
    force: np.ndarray  #: (rows, S2) slot forces (N)
    closed: np.ndarray  #: (rows, S2) bool
    impacts: np.ndarray  #: (rows,) impacts since the previous record
    unconverged: np.ndarray  #: (rows,) trial steps since the previous record whose spring laws missed the tolerance
    events: np.ndarray  #: (E, 3) step + fraction, slot, approach velocity of each impact while there is room


class ModalSystem(NamedTuple):
    """The modal equations of motion of one step at its mesh position (mass-normalised modal
    coordinates): eigenvalues lambda, modal damping c, the dynamic-mode flags d (1: with
    inertia), the load vector f, the DTE row on the dynamic modes r (the mesh dashpots' rate) and
    the drive-line shafts' twist rows r_d with their dashpots c_d."""

    lam: np.ndarray
    cdamp: np.ndarray
    dynamic: np.ndarray
    force: np.ndarray
    mesh_rate: np.ndarray
    shaft_rates: np.ndarray
    shaft_damping: np.ndarray


class Contacts(NamedTuple):
    """The slots at one instant of a mesh position (:func:`_geometry` writes the interpolated
    ones): which exist, their slot vectors U_s (rows), initial separations e_s, spring-law
    constants B and Lambda, linearisation loads and mesh-dashpot shares c_s."""

    exists: np.ndarray
    vec: np.ndarray
    gap: np.ndarray
    law_b: np.ndarray
    law_log: np.ndarray
    linear_load: np.ndarray
    c: np.ndarray


class Motion(NamedTuple):
    """Modal displacements, velocities, accelerations and the closed flags of the slots at one
    instant (the start or the end of a trial step)."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    active: np.ndarray


class StepWork(NamedTuple):
    """Work arrays of a trial step (:func:`_free_step` writes them; n modal DoFs, C = S2 + 1 + D
    columns at most): the step without its column forces and the columns' Gram matrix."""

    u_star: np.ndarray  #: (n,) u~*, the displacement predictor on the dynamic modes
    v_star: np.ndarray  #: (n,) v*
    scale: np.ndarray  #: (n,) S: beta h^2 on the dynamic modes, 1 on the quasi-static
    diag: np.ndarray  #: (n,) D
    inverse: np.ndarray  #: (n,) 1 / D
    free: np.ndarray  #: (n,) w_0 = b / D, the unknowns without the column forces
    scaled_free: np.ndarray  #: (n,) S o w_0
    weight: np.ndarray  #: (n,) S / D
    vectors: np.ndarray  #: (C, n) the columns' force directions X_j
    weighted: np.ndarray  #: (C, n) X_j o S / D
    gram: np.ndarray  #: (C, C) H_ij = M_i . (X_j / D)
    const: np.ndarray  #: (C,) p_j: U_s . u~* (a spring), r . v* (a rate)
    free_measure: np.ndarray  #: (C,) g_0 = M . w_0
    ratio: np.ndarray  #: (C,) rho_j
    slot: np.ndarray  #: (C,) the slot of a spring column; -1 the mesh dashpot, -2 - d shaft d
    kappa: np.ndarray  #: (C,) the columns' stiffness or damping in the current solve
    offsets: np.ndarray  #: (C,) p_j + e'_j
    forces: np.ndarray  #: (C,) the column forces F_j
    lu: np.ndarray  #: (C, C)
    pivots: np.ndarray  #: (C,)
    rhs: np.ndarray  #: (C,)
    measure: np.ndarray  #: (C,) M . w
    carrying: np.ndarray  #: (C,) int: the columns that carry a force in the current solve
    solution: np.ndarray  #: (n,) w
    scaled_solution: np.ndarray  #: (n,) S o w
    reach: np.ndarray  #: (S2,) -(U_s . u) of the closed springs at the trial step's end


@kernel
def _step_work(n, slots, columns):
    """Zeroed :class:`StepWork` for n modal DoFs, ``slots`` slots and at most ``columns`` columns."""
    return StepWork(
        np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
        np.zeros((columns, n)), np.zeros((columns, n)), np.zeros((columns, columns)), np.zeros(columns),
        np.zeros(columns), np.zeros(columns), np.zeros(columns, dtype=np.int64), np.zeros(columns),
        np.zeros(columns), np.zeros(columns), np.zeros((columns, columns)), np.zeros(columns, dtype=np.int64),
        np.zeros(columns), np.zeros(columns), np.zeros(columns, dtype=np.int64), np.zeros(n), np.zeros(n),
        np.zeros(slots),
    )  # fmt: skip


class Trial(NamedTuple):
    """What a trial step (:func:`_trial`) reads besides its length and the contact geometry, and
    where it writes."""

    system: ModalSystem
    unilateral: bool
    tolerance: float  #: N: the spring laws' force error accepted
    guess: np.ndarray  #: Newton's start: the spring forces expected at the step end
    start: Motion  #: the run's state, advanced in place when a trial step is accepted
    end: Motion  #: the trial step's end state
    k: np.ndarray  #: work: the laws' linearisations k_s (-(U_s.u) - e'_s)
    offset: np.ndarray  #: work: their offsets e'_s
    removed: np.ndarray  #: the springs the contact-loss iteration opened
    forces_start: np.ndarray  #: the springs' forces of the run's state
    forces_end: np.ndarray  #: the springs' forces at the trial step's end


@kernel(inline=True)
def _dot(x, y):
    """x . y of two contiguous vectors with four partial sums (lanes q mod 4, added in pairs):
    a loop the compiler turns into SIMD without reordering any sum, unlike one accumulator (a
    chain of dependent additions) or a BLAS call (its overhead exceeds the work at these sizes)."""
    n = x.shape[0]
    s0 = s1 = s2 = s3 = 0.0
    top = n - n % 4
    for q in range(0, top, 4):
        s0 += x[q] * y[q]
        s1 += x[q + 1] * y[q + 1]
        s2 += x[q + 2] * y[q + 2]
        s3 += x[q + 3] * y[q + 3]
    for q in range(top, n):
        s0 += x[q] * y[q]
    return (s0 + s1) + (s2 + s3)


@kernel(inline=True)
def _rows_dot(x, i, y, j):
    """x[i] . y[j] of two rows of C-contiguous matrices, as :func:`_dot` (no row views: each view
    costs a reference count)."""
    n = x.shape[1]
    s0 = s1 = s2 = s3 = 0.0
    top = n - n % 4
    for q in range(0, top, 4):
        s0 += x[i, q] * y[j, q]
        s1 += x[i, q + 1] * y[j, q + 1]
        s2 += x[i, q + 2] * y[j, q + 2]
        s3 += x[i, q + 3] * y[j, q + 3]
    for q in range(top, n):
        s0 += x[i, q] * y[j, q]
    return (s0 + s1) + (s2 + s3)


@kernel
def _geometry(tables, z, xi, out):
    """Slot vectors, spring-law constant Lambda, linearisation load, damping and initial
    separation at the fraction xi of position z's angular interval, written into ``out``
    (:class:`Contacts`), from ``tables`` = (slot_vectors, slot_vectors_next, slot_law_log,
    slot_law_log_next, slot_linear_load, slot_linear_load_next, slot_damping, slot_damping_next,
    slot_gap, slot_gap_next) of :class:`KernelOperators` (only these: numba passes every array of
    a tuple argument, and a call with all the operators cost 3-5 % of the stepper's speed)."""
    vectors, vectors_next, log, log_next, load, load_next, damping, damping_next, gaps, gaps_next = tables
    out_u, exists = out.vec, out.exists
    for s in range(vectors.shape[1]):
        if exists[s]:  # the rows of the slots that do not exist are never read
            here, there, row = vectors[z, s], vectors_next[z, s], out_u[s]
            for q in range(row.shape[0]):  # contiguous rows, no temporaries
                row[q] = (1.0 - xi) * here[q] + xi * there[q]
    out_e, out_log, out_load, out_c = out.gap, out.law_log, out.linear_load, out.c
    for s in range(out_e.shape[0]):  # element loops: no temporary arrays
        out_e[s] = (1.0 - xi) * gaps[z, s] + xi * gaps_next[z, s]
        out_log[s] = (1.0 - xi) * log[z, s] + xi * log_next[z, s]
        out_load[s] = (1.0 - xi) * load[z, s] + xi * load_next[z, s]
        out_c[s] = (1.0 - xi) * damping[z, s] + xi * damping_next[z, s]


@kernel
def _slot_force(delta, unilateral, compliance, log_constant, linear_load, floor):
    """Spring force at the compression delta: the law F(delta) (0 when open); ``unilateral``
    False: the law linearised at ``linear_load``, also in tension."""
    if unilateral:
        return law_force(delta, compliance, log_constant)
    k, offset = law_linearisation(linear_load, compliance, log_constant, 0.0, floor)
    return k * (delta - offset)


@kernel(inline=True)
def _flank_dashpots(c, active, exists, out):
    """Mesh dashpot of each flank: the sum of the closed pairs' shares c_s (0 when the flank is open)."""
    half = max(c.shape[0] // 2, 1)
    out[:] = 0.0
    for s in range(c.shape[0]):
        if active[s] and exists[s]:
            out[min(s // half, 1)] += c[s]


@kernel
def _lu_factor(a, pivots):
    """LU factorisation with partial pivoting, in place (Golub & Van Loan, Algorithm 3.4.1): the
    unit lower factor below the diagonal of ``a``, the upper on and above it; ``pivots[k]`` the
    row swapped with row k. For the columns' matrix of a step (a few to a few tens of columns):
    numba's ``np.linalg.solve`` costs about 10 s of compilation and factorises at every call."""
    n = a.shape[0]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(a[i, k]) > abs(a[p, k]):
                p = i
        pivots[k] = p
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
        for i in range(k + 1, n):
            a[i, k] /= a[k, k]
            for j in range(k + 1, n):
                a[i, j] -= a[i, k] * a[k, j]


@kernel
def _lu_solve(lu, pivots, b):
    """x with A x = b from :func:`_lu_factor`'s (lu, pivots): the row swaps, then forward and back
    substitution."""
    n = lu.shape[0]
    x = b.copy()
    for k in range(n):
        p = pivots[k]
        if p != k:
            x[k], x[p] = x[p], x[k]
    for i in range(n):
        for j in range(i):
            x[i] -= lu[i, j] * x[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= lu[i, j] * x[j]
        x[i] /= lu[i, i]
    return x


@kernel(inline=True)
def _free_step(h, system, contacts, active, start, work):
    """The trial step of length h from ``start`` without its column forces, into ``work``
    (:class:`StepWork`); returns the number of columns.

    Unknowns w: the end accelerations of the dynamic modes (``dynamic`` = 1; Newmark,
    u = u* + beta h^2 a, v = v* + gamma h a) and the end displacements of the quasi-static
    modes (0: above the resolved band, no inertia, lambda x + c (x - x_0) / h = f - contact:
    their static flexibility and the modal damping of their deformation, its rate the backward
    difference from the step's start x_0, stay in the model, their unresolved ringing does not).
    With u = u~* + S o w (S = beta h^2 on dynamic modes, 1 on quasi-static ones, u~* the
    predictor on the dynamic modes) the step is D o w = b + sum_j F_j X_j, with
    D = d o (1 + gamma h c + beta h^2 lambda) + (1 - d) o (lambda + c / h),
    b = f - d o (c v* + lambda u*) + (1 - d) o c u_0 / h, and the column forces F_j along X_j:
    each spring closed at the start (X_j = U_s), the mesh dashpot on the DTE rate (X_j = r, the
    DTE row on the dynamic modes) and each drive-line shaft's dashpot on its twist rate (X_j = r_d).
    Each column reads its measure M_j . w, M_j = rho_j S o X_j (rho_j = 1 for a spring, whose
    compression is -(U_s . u) - e_s; gamma / (beta h) for a rate, r . v = r . v* + gamma h r . w):
    so w = w_0 + sum_j F_j X_j / D with w_0 = b / D, and M . w = g_0 + H F with
    g_0 = M . w_0 and H_ij = M_i . (X_j / D) = rho_i sum_q S_q X_iq X_jq / D_q (a symmetric Gram
    matrix, row-scaled). What depends on the forces is then a problem in the few columns
    (:func:`_column_forces`); the n-sized work is done once per trial step."""
    lam, cdamp, dynamic, force, mesh_rate, shaft_rates, shaft_damping = system
    exists, vec = contacts.exists, contacts.vec
    u, v, a = start.u, start.v, start.a  # locals: a field read in a loop costs a reference count each time
    u_star, v_star, scale, diag, inverse, free, scaled_free, weight = work[:8]
    vectors, weighted, gram, const, free_measure, ratio, slot = work[8:15]
    n = u.shape[0]
    for q in range(n):  # element loops: no temporary arrays
        d = dynamic[q]
        u_star[q] = d * (u[q] + h * v[q] + (0.5 - BETA) * h * h * a[q])
        v_star[q] = d * (v[q] + (1.0 - GAMMA) * h * a[q])
        scale[q] = d * (BETA * h * h) + (1.0 - d)
        diag[q] = d * (1.0 + GAMMA * h * cdamp[q] + BETA * h * h * lam[q]) + (1.0 - d) * (lam[q] + cdamp[q] / h)
        base = force[q] - d * (cdamp[q] * v_star[q] + lam[q] * u_star[q]) + (1.0 - d) * (cdamp[q] / h) * u[q]
        inverse[q] = 1.0 / diag[q]
        free[q] = base * inverse[q]
        scaled_free[q] = scale[q] * free[q]
        weight[q] = scale[q] * inverse[q]
    count = 0
    for s in range(exists.shape[0]):
        if exists[s] and active[s]:  # the iterations only open springs: the open ones need no column
            vectors[count] = vec[s]
            slot[count], ratio[count], const[count] = s, 1.0, _dot(vec[s], u_star)
            count += 1
    rate_ratio = GAMMA / (BETA * h)
    vectors[count] = mesh_rate
    slot[count], ratio[count], const[count] = -1, rate_ratio, _dot(mesh_rate, v_star)
    count += 1
    for d in range(shaft_damping.shape[0]):
        vectors[count] = shaft_rates[d]
        slot[count], ratio[count], const[count] = -2 - d, rate_ratio, _dot(shaft_rates[d], v_star)
        count += 1
    for j in range(count):
        row, out = vectors[j], weighted[j]
        for q in range(n):
            out[q] = row[q] * weight[q]
        free_measure[j] = ratio[j] * _dot(row, scaled_free)
    for i in range(count):
        for j in range(i, count):
            g = _rows_dot(vectors, i, weighted, j)
            gram[i, j], gram[j, i] = ratio[i] * g, ratio[j] * g
    return count


@kernel(inline=True)
def _solve_columns(work, count, kappa, offsets, tolerance):
    """The column forces F of a trial step (:func:`_free_step`) whose columns act as
    F_j = -kappa_j (p_j + M_j . w) (``offsets`` = p, ``kappa`` 0 for a column that carries none):
    (I + diag(kappa) H) F = -kappa o (p + g_0) by LU with partial pivoting, into ``work.forces``,
    and the columns' measures M . w = g_0 + H F into ``work.measure``. Returns whether it also
    wrote the unknowns w into ``work.solution``.

    Where the round-off of that equation, REFINE_ROUND_OFF eps max_i kappa_i (|p_i| + |g_0,i| +
    sum_j |H_ij F_j|), exceeds REFINE_FRACTION of the spring laws' force ``tolerance`` (N), one step
    of iterative refinement follows: w = w_0 + sum_j F_j X_j / D, the columns' residual
    r = -kappa o (p + M . w) - F from M . w of that w, dF = (I + diag(kappa) H)^-1 r,
    w += sum_j dF_j X_j / D, M . w += H dF. That happens where a quasi-static mode is nearly
    free: w_0 is then far larger than w, and w holds round-off of w_0's size that g_0 + H F
    cannot see and the residual sees through the springs' stiffness, as a direct solve's
    refinement would."""
    gram, free_measure, lu, pivots, rhs = work.gram, work.free_measure, work.lu, work.pivots, work.rhs
    vectors, inverse, scale, ratio = work.vectors, work.inverse, work.scale, work.ratio
    forces, measure, w, sw, carrying = work.forces, work.measure, work.solution, work.scaled_solution, work.carrying
    m = 0
    for j in range(count):  # the columns that carry a force: the others' equation is F_j = 0
        forces[j] = 0.0
        if kappa[j] != 0.0:
            carrying[m] = j
            m += 1
    for a in range(m):
        i = carrying[a]
        for b in range(m):
            lu[a, b] = kappa[i] * gram[i, carrying[b]]
        lu[a, a] += 1.0
        rhs[a] = -kappa[i] * (offsets[i] + free_measure[i])
    _lu_factor(lu[:m, :m], pivots[:m])
    solved = _lu_solve(lu[:m, :m], pivots[:m], rhs[:m])
    for a in range(m):
        forces[carrying[a]] = solved[a]
    round_off = 0.0
    for i in range(count):
        size = abs(offsets[i]) + abs(free_measure[i])
        g = free_measure[i]
        for j in range(count):
            g += gram[i, j] * forces[j]
            size += abs(gram[i, j] * forces[j])
        measure[i] = g
        round_off = max(round_off, REFINE_ROUND_OFF * EPSILON * kappa[i] * size)
    if round_off <= REFINE_FRACTION * tolerance:
        return False
    _unknowns(work, count)
    for q in range(w.shape[0]):
        sw[q] = scale[q] * w[q]
    for i in range(count):
        measure[i] = ratio[i] * _dot(vectors[i], sw)
    for a in range(m):
        i = carrying[a]
        rhs[a] = -kappa[i] * (offsets[i] + measure[i]) - forces[i]
    correction = _lu_solve(lu[:m, :m], pivots[:m], rhs[:m])
    rhs[:count] = 0.0  # now dF of every column
    for a in range(m):
        rhs[carrying[a]] = correction[a]
        forces[carrying[a]] += correction[a]
    _add_columns(w, vectors, inverse, rhs, count)
    for i in range(count):
        for j in range(count):
            measure[i] += gram[i, j] * rhs[j]
    return True


@kernel(inline=True)
def _add_columns(w, vectors, inverse, forces, count):
    """w += sum_j F_j X_j / D over the first ``count`` columns."""
    for j in range(count):
        f = forces[j]
        for q in range(w.shape[0]):
            w[q] += f * vectors[j, q] * inverse[q]


@kernel(inline=True)
def _unknowns(work, count):
    """The unknowns w = w_0 + sum_j F_j X_j / D of the column forces ``work.forces``, into
    ``work.solution``."""
    work.solution[:] = work.free
    _add_columns(work.solution, work.vectors, work.inverse, work.forces, count)


def _dense_columns(work, count, kappa, offsets, tolerance):
    """What :func:`_solve_columns` computes, from the Newmark matrix assembled in full,
    D + sum_j kappa_j X_j M_j^T, solved by LAPACK: [D + sum_j kappa_j X_j M_j^T] w =
    D o w_0 - sum_j kappa_j p_j X_j with one step of iterative refinement, then
    M . w and F_j = -kappa_j (p_j + M_j . w). The python engine of :func:`integrate` runs it in
    its place (``tolerance`` unused: it always refines)."""
    vectors, scale, diag, ratio = work.vectors[:count], work.scale, work.diag, work.ratio[:count]
    measures = ratio.reshape(-1, 1) * scale * vectors
    matrix = np.diag(diag) + vectors.T @ (kappa[:count].reshape(-1, 1) * measures)
    rhs = diag * work.free - vectors.T @ (kappa[:count] * offsets[:count])
    w = np.linalg.solve(matrix, rhs)
    work.solution[:] = w + np.linalg.solve(matrix, rhs - matrix @ w)  # one step of iterative refinement
    work.measure[:count] = measures @ work.solution
    work.forces[:count] = -kappa[:count] * (offsets[:count] + work.measure[:count])
    return True


@kernel(inline=True)
def _end_motion(h, work, count, solved, dynamic, end):
    """The trial step's end state from its column forces: the unknowns w = w_0 + sum_j F_j X_j / D
    into ``work.solution`` unless ``solved`` (:func:`_solve_columns` wrote them), then
    u = u~* + S o w, a = d o w, v = v* + gamma h a (:func:`_free_step`)."""
    u_star, v_star, scale, w = work.u_star, work.v_star, work.scale, work.solution
    if not solved:
        _unknowns(work, count)
    u_new, v_new, a_new = end.u, end.v, end.a
    for q in range(w.shape[0]):
        u_new[q] = u_star[q] + scale[q] * w[q]
        a_new[q] = dynamic[q] * w[q]
        v_new[q] = v_star[q] + GAMMA * h * a_new[q]


@kernel(inline=True)
def _column_forces(work, count, contacts, trial):
    """The trial step's column forces (:func:`_solve_columns`) with the closed springs linear,
    k_s (-(U_s.u) - e'_s) (:func:`nlrom.contact.local.law_linearisation`), and each closed
    spring's reach -(U_s.u) = -(p_s + M_s . w) at the step's end into ``work.reach``, with the
    contact-loss iteration ([Bruzzone-NLROM] Fig. 2): closed springs whose compression
    -(U_s.u) - e_s (the true gap e_s) ends negative are opened one at a time (the most open first)
    and the forces solved again. The mesh dashpot of a flank in contact acts on the DTE rate, as
    the lumped models' mesh damping does: the sum of the closed pairs' shares c_s. Writes
    ``trial.end.active``, ``trial.removed`` (the springs opened); returns whether the last solve
    wrote the unknowns w (:func:`_end_motion`)."""
    k, offset, removed, active_new = trial.k, trial.offset, trial.removed, trial.end.active
    exists, gap, c = contacts.exists, contacts.gap, contacts.c
    slot, const, kappa, offsets = work.slot, work.const, work.kappa, work.offsets
    reach, measure = work.reach, work.measure
    shaft_damping = trial.system.shaft_damping
    active_new[:] = trial.start.active
    removed[:] = False
    flank = np.zeros(2)
    solved = False
    for _ in range(gap.shape[0] + 1):
        _flank_dashpots(c, active_new, exists, flank)
        for j in range(count):
            s = slot[j]
            if s >= 0:
                kappa[j] = k[s] if active_new[s] else 0.0
                offsets[j] = const[j] + offset[s]
            else:
                kappa[j] = flank[0] + flank[1] if s == -1 else shaft_damping[-2 - s]
                offsets[j] = const[j]
        solved = _solve_columns(work, count, kappa, offsets, trial.tolerance)
        worst, worst_delta = -1, 0.0
        for j in range(count):
            s = slot[j]
            if s >= 0 and active_new[s]:
                reach[s] = -(const[j] + measure[j])
                delta = reach[s] - gap[s]
                if delta < worst_delta:
                    worst, worst_delta = s, delta
        if worst < 0 or not trial.unilateral:
            return solved
        active_new[worst] = False  # tension: open the contact and repeat the step
        removed[worst] = True
    return solved


@kernel
def _trial(h, contacts, trial, work):
    """One Newmark step of length h with every closed contact on its spring law
    delta_s = delta(F_s) (:func:`nlrom.contact.local.law_compression`, the local contact law at
    the instantaneous compression): Newton's method on the forces, each iteration the column
    forces of :func:`_column_forces` with the laws linearised at the last iteration's forces (the
    first at ``trial.guess``), until every closed spring's force is within ``trial.tolerance``
    (N) of its law at the end compression (the error (delta(F) - delta) / delta'(F)); the end
    forces go to ``trial.forces_end``, the end state to ``trial.end`` (:func:`_end_motion`). The
    contact-loss iteration runs inside each, on the true gaps. The step's n-sized work is done
    once before the iterations (:func:`_free_step`) and once after them; they work in the columns.
    ``unilateral`` False: one linear step, each law linearised at the linearisation load.
    Returns False where NEWTON_ITERATIONS did not converge (the last iteration's state is kept)."""
    exists, _, gap, law_b, law_log, linear_load = contacts[:6]
    unilateral, tolerance, guess, start, end, k, offset = trial[1:8]
    forces, active, active_new, reach = trial.forces_end, start.active, end.active, work.reach
    s2 = gap.shape[0]
    for s in range(s2):
        if exists[s] and active[s]:  # the iteration only opens springs: the open ones need no linearisation
            f0 = guess[s] if unilateral else linear_load[s]
            k[s], offset[s] = law_linearisation(f0, law_b[s], law_log[s], gap[s], tolerance)
    count = _free_step(h, trial.system, contacts, active, start, work)
    converged, solved = False, False
    for _ in range(NEWTON_ITERATIONS):
        solved = _column_forces(work, count, contacts, trial)
        converged = True
        for s in range(s2):
            forces[s] = 0.0
            if active_new[s] and exists[s]:
                linear = k[s] * (reach[s] - offset[s])
                forces[s] = linear
                if not unilateral:
                    continue
                if linear > tolerance:
                    law, slope = law_compression(linear, law_b[s], law_log[s])
                    error = (law - (reach[s] - gap[s])) / slope
                else:  # (nearly) unloaded by the linearisation though compressed: the law's own force
                    linear = law_force(reach[s] - gap[s], law_b[s], law_log[s])
                    error = linear - forces[s]
                if abs(error) > tolerance:
                    converged = False
                    k[s], offset[s] = law_linearisation(linear, law_b[s], law_log[s], gap[s], tolerance)
        if converged:
            break
    _end_motion(h, work, count, solved, trial.system.dynamic, end)
    return converged


@kernel
def _equilibrium_acceleration(system, contacts, motion, spring_force):
    """a = f - c v - lambda u + sum_A F_s U_s - sum_f c_f r (r.v) - sum_d c_d r_d (r_d.v) on the
    dynamic modes (mass-normalised modal coordinates, F_s the springs' forces, r_d the shafts'
    twist rows), 0 on the quasi-static ones; written to ``motion.a``."""
    lam, cdamp, dynamic, force, mesh_rate, shaft_rates, shaft_damping = system
    u, v, a, active = motion
    exists, vec, c = contacts.exists, contacts.vec, contacts.c
    a[:] = force - cdamp * v - lam * u
    flank = np.zeros(2)
    _flank_dashpots(c, active, exists, flank)
    a -= mesh_rate * ((flank[0] + flank[1]) * (mesh_rate @ v))
    for d in range(shaft_damping.shape[0]):
        a -= shaft_rates[d] * (shaft_damping[d] * (shaft_rates[d] @ v))
    for s in range(exists.shape[0]):
        if active[s] and exists[s]:
            a += vec[s] * spring_force[s]
    a *= dynamic


@kernel
def _spring_forces(unilateral, tolerance, contacts, u, active, out):
    """Each closed spring's force at the displacements u (:func:`_slot_force`), 0 for the open."""
    exists, vec, gap, law_b, law_log, linear_load = contacts[:6]
    for s in range(exists.shape[0]):
        out[s] = 0.0
        if active[s] and exists[s]:
            out[s] = _slot_force(-_dot(vec[s], u) - gap[s], unilateral, law_b[s], law_log[s], linear_load[s], tolerance)


@kernel
def _system(ops, steps, i, z):
    """The :class:`ModalSystem` of step i at position z; its load vector
    f = T_b(t) b + alpha (j_p + j_g / i_g) holds the brake torque and the pinion's angular
    acceleration alpha (the rows of ``ops.brake``, ``inertia_pinion``, ``inertia_gear``)."""
    alpha = steps.alpha_pinion[i]
    force = (
        steps.brake_torque[i] * ops.brake[z]
        + alpha * ops.inertia_pinion[z]
        + (alpha / ops.gear_ratio) * ops.inertia_gear[z]
    )
    dynamic = ops.dynamic_modes[z]
    return ModalSystem(
        ops.eigenvalues[z], ops.modal_damping[z], dynamic, force, dynamic * ops.dte_row[z],
        ops.shaft_rows[z] * dynamic, ops.shaft_damping,
    )  # fmt: skip


@kernel
def _accept(trial):
    """The trial step's end becomes the run's state: motion and spring forces."""
    (u, v, a, active), (u_end, v_end, a_end, active_end) = trial.start, trial.end
    u[:], v[:], a[:], active[:] = u_end, v_end, a_end, active_end
    trial.forces_start[:] = trial.forces_end


@kernel
def _closing_contact(tables, z, xs, start_contacts, contacts, trial, d_start):
    """The earliest open contact that closes within the trial step just taken: (slot, the
    fraction tau of the step at which its compression, linear in time, crosses zero, its end
    compression); (-1, 2, 0) if none. The compressions at the step start (the fraction xs of
    position z, into ``d_start``, with ``start_contacts`` at xs) are computed only if one closes."""
    target, tau, d_high = -1, 2.0, 0.0
    exists, vec, gap = contacts.exists, contacts.vec, contacts.gap
    start_vec, start_gap, u_start = start_contacts.vec, start_contacts.gap, trial.start.u
    u_end, active_end, removed = trial.end.u, trial.end.active, trial.removed
    starts_known = False
    for s in range(gap.shape[0]):
        if exists[s] and not active_end[s] and not removed[s]:
            d_end = -_dot(vec[s], u_end) - gap[s]
            if d_end > 0.0:
                if not starts_known:
                    _geometry(tables, z, xs, start_contacts)
                    for q in range(gap.shape[0]):
                        d_start[q] = -_dot(start_vec[q], u_start) - start_gap[q]
                    starts_known = True
                t = d_start[s] / (d_start[s] - d_end) if d_start[s] < 0.0 else 0.0
                if t < tau:
                    target, tau = s, t
                    d_high = d_end
    return target, tau, d_high


@kernel
def _locate_impact(tables, z, xs, width, dt, target, tau, d_start, d_high, contacts, trial, work):
    """Regula falsi (Illinois, :func:`nlrom.bracketing.illinois_step`) on the compression of the
    closing contact ``target`` within what is left of a step: dt long, spanning ``width`` of
    position z's interval from xs, from the compressions ``d_start``
    (< 0) and ``d_high`` (> 0) at its ends: the trial step to the located instant, whose end is
    left in ``trial.end``. Returns (tau, the trial steps whose spring laws missed the tolerance)."""
    low, high, d_low = 0.0, 1.0, d_start
    side = 0
    missed = 0
    vec, gap, u_end = contacts.vec, contacts.gap, trial.end.u
    for _ in range(LOCATE_ITERATIONS):
        _geometry(tables, z, xs + tau * width, contacts)
        if not _trial(tau * dt, contacts, trial, work):
            missed += 1
        d = -_dot(vec[target], u_end) - gap[target]
        if abs(d) <= LOCATE_TOLERANCE * abs(d_start):
            break
        low, d_low, high, d_high, side = illinois_step(tau, d, low, d_low, high, d_high, side)
        tau = low + (high - low) * (-d_low) / (d_high - d_low)
    return tau, missed


@kernel
def _impulse(dynamic, slot_vector, restitution, v):
    """The restitution impulse of a closing contact ([Bruzzone-NLROM] eq. 5, generalised): on
    the modes with inertia, U_d = d o U_s, v += (1 + e) v^- / (U_d . U_d) U_d turns the approach
    velocity v^- = -(U_d . v) into -e v^-. Returns v^- (m/s); none is applied where v^- <= 0."""
    us = dynamic * slot_vector
    approach = -(us @ v)
    if approach > 0.0 and us @ us > 0.0:
        v += ((1.0 + restitution) * approach / (us @ us)) * us
        return approach
    return 0.0


@kernel
def _advance(steps, tables, i, z, contacts, start_contacts, trial, work, engaged, loaded, events, counts):
    """Step i of ``steps`` at position z, in place of ``trial.start``: trial steps, each split at
    the earliest contact that closes within it (:func:`_closing_contact`, :func:`_locate_impact`)
    and given its restitution impulse (:func:`_impulse`) there. The re-closing of an ``engaged``
    pair that the static LTCA loads (``loaded``) is a counted impact, logged in ``events``
    (step + fraction, slot, approach velocity) while there is room. ``counts`` = [impacts,
    trial steps whose laws missed the tolerance, events logged], updated. Leaves ``contacts``
    at the step's end."""
    g = steps.first + i
    j = g % steps.substeps
    xi0 = j / steps.substeps if steps.advance else 0.0
    xi1 = (j + 1) / steps.substeps if steps.advance else 0.0
    dt, restitution, unilateral = steps.dt[i], steps.restitution, trial.unilateral
    vec, start_vec, dynamic, v, active = (
        contacts.vec,
        start_contacts.vec,
        trial.system.dynamic,
        trial.start.v,
        trial.start.active,
    )
    s2 = contacts.gap.shape[0]
    d_start = np.empty(s2)
    left = 1.0  # fraction of the step still to integrate
    for event in range(2 * s2 + 2):
        xs = xi1 - left * (xi1 - xi0)
        _geometry(tables, z, xi1, contacts)
        if not _trial(left * dt, contacts, trial, work):
            counts[1] += 1
        target, tau, d_high = -1, 2.0, 0.0
        if unilateral and event < 2 * s2 + 1:
            target, tau, d_high = _closing_contact(tables, z, xs, start_contacts, contacts, trial, d_start)
        if target < 0:
            _accept(trial)
            return  # contacts hold the geometry at xi1
        if tau > 0.0:
            tau, missed = _locate_impact(
                tables,
                z,
                xs,
                left * (xi1 - xi0),
                left * dt,
                target,
                tau,
                d_start[target],
                d_high,
                contacts,
                trial,
                work,
            )
            counts[1] += missed
            _accept(trial)
        else:
            vec[:, :] = start_vec
        approach = _impulse(dynamic, vec[target], restitution, v)
        if approach > 0.0 and engaged[target] and loaded[target]:
            counts[0] += 1
            if counts[2] < events.shape[0]:
                events[counts[2], 0] = g + 1.0 - left + tau * left
                events[counts[2], 1] = target
                events[counts[2], 2] = approach
                counts[2] += 1
        active[target] = True
        left -= tau * left
        if left <= 1e-12:
            break
    _geometry(tables, z, xi1, contacts)  # the step ended on a located impact


@kernel
def _engagement(records, row, contacts, motion, spring_force, engaged, loaded, mesh_rate):
    """After a step: marks the closed pairs ``engaged`` and, if ``row`` >= 0, writes the record
    row's closed flags and slot forces (the spring's force plus the dashpot's c_s times the
    flank's compression rate). Returns whether a loaded drive pair stands open (contact loss)."""
    exists, c, active, v = contacts.exists, contacts.c, motion.active, motion.v
    closed_rows, force_rows = records.closed, records.force
    s2 = exists.shape[0]
    half = s2 // 2
    lost = False
    for s in range(s2):
        closed = active[s] and exists[s]
        engaged[s] = engaged[s] or closed
        if loaded[s] and not closed and s < half:
            lost = True
        if row >= 0:
            closed_rows[row, s] = closed
            rate = _dot(mesh_rate, v) if s < half else -_dot(mesh_rate, v)  # compression rate of the flank
            force_rows[row, s] = spring_force[s] + c[s] * rate if closed else 0.0
    return lost


@kernel
def _next_position(ops, steps, tables, i, z, trial, engaged, forces_last, contacts):
    """After the last substep of position z: the state to the next position's basis by the modal
    transfers, each tooth pair's contact state, engagement and last force to its slot there
    (``slot_next``), the pairs entering the mesh closed where compressed (every drive pair when
    not unilateral), the springs' forces and the accelerations from the equation of motion.
    ``contacts``' arrays are left at the next position's start. Returns its index."""
    u, v, a, active = trial.start
    nxt = (z + 1) % ops.eigenvalues.shape[0]
    s2 = contacts.gap.shape[0]
    here = Contacts(
        ops.slot_exists[nxt], contacts.vec, contacts.gap, ops.slot_law_compliance[nxt], contacts.law_log,
        contacts.linear_load, contacts.c,
    )  # fmt: skip
    u[:] = ops.transfer_displacement[z] @ u
    leading = ops.transfer.shape[1]  # the velocity lives on the leading (dynamic) modes: their block
    v[:leading] = ops.transfer[z] @ v[:leading]
    v[leading:] = 0.0
    v *= ops.dynamic_modes[nxt]
    _geometry(tables, nxt, 0.0, here)
    active_new, forces_new = trial.end.active, trial.forces_end  # work arrays here
    engaged_next = np.zeros(s2, dtype=np.bool_)
    active_new[:] = False
    forces_new[:] = 0.0
    successor, entering, vec, gap = ops.slot_next[z], ops.slot_entering[nxt], here.vec, here.gap
    for s in range(s2):  # each tooth pair keeps its state; entering pairs close where compressed
        if successor[s] >= 0:
            active_new[successor[s]] = active[s]
            engaged_next[successor[s]] = engaged[s]
            forces_new[successor[s]] = forces_last[s]
    forces_last[:] = forces_new
    for s in range(s2):
        if entering[s]:
            if trial.unilateral:
                active_new[s] = (-(vec[s] @ u) - gap[s]) >= 0.0
            else:  # linear: the drive contacts are springs, the coast flanks stay apart
                active_new[s] = s < s2 // 2
            engaged_next[s] = active_new[s]
    active[:] = active_new
    engaged[:] = engaged_next
    _spring_forces(trial.unilateral, trial.tolerance, here, u, active, trial.forces_start)
    _equilibrium_acceleration(_system(ops, steps, i, nxt), here, trial.start, trial.forces_start)
    return nxt


@kernel
def run_steps(ops, steps, state, records):
    """Advance the ``steps`` (:class:`Steps`) on the operators ``ops`` (:class:`KernelOperators`)
    in place of ``state`` (:class:`StepperState`), writing ``records`` (:class:`Records`).

    Step g = steps.first + i lies in position (g // substeps) mod N at substep g mod substeps
    (``advance`` False: position 0, fixed geometry, no transfers). Each step is
    :func:`_advance`; after a position's last substep :func:`_next_position` moves the state on.
    Every ``stride`` steps one record is written: DTE, slot forces, closed flags, and the impacts
    since the previous record. An impact is the re-closing of a pair that has been in contact
    since it entered the mesh, where the static LTCA loads it (``slot_loaded``): a vibro-impact
    after contact loss. A pair's first engagement (e.g. at the end of a tip relief) and the
    grazing of a pair that the static solution has all but unloaded get the same restitution
    impulse but are not counted. Each impact is logged in ``records.events`` (step + fraction,
    slot, approach velocity m/s) while there is room. Returns the number of steps in which a
    loaded drive pair stands open."""
    tables = (
        ops.slot_vectors, ops.slot_vectors_next, ops.slot_law_log, ops.slot_law_log_next, ops.slot_linear_load,
        ops.slot_linear_load_next, ops.slot_damping, ops.slot_damping_next, ops.slot_gap, ops.slot_gap_next,
    )  # fmt: skip
    n, s2, positions = state.u.shape[0], ops.slot_gap.shape[1], ops.eigenvalues.shape[0]
    first, substeps, stride = steps.first, steps.substeps, steps.stride
    vec, vec_start = np.empty((s2, n)), np.empty((s2, n))
    law_log, load, c, e = np.empty(s2), np.empty(s2), np.empty(s2), np.empty(s2)
    log_start, load_start, c_start, e_start = np.empty(s2), np.empty(s2), np.empty(s2), np.empty(s2)
    start = Motion(state.u, state.v, state.a, state.active)
    end = Motion(np.empty(n), np.empty(n), np.empty(n), np.zeros(s2, dtype=np.bool_))
    forces, forces_new, forces_last, guess = np.zeros(s2), np.zeros(s2), np.zeros(s2), np.zeros(s2)
    k_work, offset_work, removed = np.zeros(s2), np.zeros(s2), np.zeros(s2, dtype=np.bool_)
    work = _step_work(n, s2, s2 + 1 + ops.shaft_damping.shape[0])
    counts = np.zeros(3, dtype=np.int64)  # impacts and unconverged trial steps since the last record, events logged
    loss_steps = 0
    if steps.dt.shape[0] > 0:  # the springs' forces at the start: the laws at the compressions
        z = (first // substeps) % positions if steps.advance else 0
        here = Contacts(ops.slot_exists[z], vec, e, ops.slot_law_compliance[z], law_log, load, c)
        _geometry(tables, z, (first % substeps) / substeps if steps.advance else 0.0, here)
        _spring_forces(steps.unilateral, steps.force_tolerance, here, state.u, state.active, forces)
    for i in range(steps.dt.shape[0]):
        g = first + i
        z = (g // substeps) % positions if steps.advance else 0
        system = _system(ops, steps, i, z)
        contacts = Contacts(ops.slot_exists[z], vec, e, ops.slot_law_compliance[z], law_log, load, c)
        start_contacts = Contacts(
            ops.slot_exists[z], vec_start, e_start, ops.slot_law_compliance[z], log_start, load_start, c_start
        )
        for s in range(s2):  # Newton's start: the forces extrapolated from the last two steps
            trend = 2.0 * forces[s] - forces_last[s]
            guess[s] = trend if forces_last[s] > 0.0 and trend > 0.0 else forces[s]
        forces_last[:] = forces
        trial = Trial(
            system, steps.unilateral, steps.force_tolerance, guess, start, end, k_work, offset_work, removed, forces,
            forces_new,
        )  # fmt: skip
        _advance(steps, tables, i, z, contacts, start_contacts, trial, work, state.engaged, ops.slot_loaded[z],
                 records.events, counts)  # fmt: skip
        row = (i + 1) // stride - 1 if (g + 1) % stride == 0 else -1
        if _engagement(records, row, contacts, start, forces, state.engaged, ops.slot_loaded[z], system.mesh_rate):
            loss_steps += 1
        if steps.advance and g % substeps == substeps - 1:
            z = _next_position(ops, steps, tables, i, z, trial, state.engaged, forces_last, contacts)
        if row >= 0:
            records.dte[row] = ops.dte_row[z] @ state.u
            records.impacts[row] = counts[0]
            records.unconverged[row] = counts[1]
            counts[0] = 0
            counts[1] = 0
    return loss_steps


def modal_energy(eigenvalues, slot_vectors, slot_stiffness, slot_offset, u, v) -> float:
    """Kinetic plus strain energy of the linear coupled system, every contact the linear spring
    k_s (-(U_s.u) - e'_s) (:func:`nlrom.contact.local.law_linearisation`)."""
    contact = slot_vectors.T @ u + slot_offset
    return float(0.5 * v @ v + 0.5 * (eigenvalues * u) @ u + 0.5 * (slot_stiffness * contact) @ contact)


def integrate(
    ops,
    state: StepperState,
    dt,
    alpha=None,
    first: int = 0,
    substeps: int = 1,
    stride: int = 1,
    restitution: float = 0.6,
    brake_torque: float | None = None,
    advance: bool = True,
    unilateral: bool = True,
    engine: str = "numba",
) -> tuple[dict, int]:
    """Advance ``state`` in place by the steps ``dt`` (s) of a run on ``ops``
    (:class:`nlrom.dynamics.operators.StepperOperators`) with the pinion's angular acceleration
    ``alpha`` and the gear brake torque ``brake_torque`` (N m, scalar or per step; default
    T r_bg / r_bp at the operators' torque). ``engine="python"`` runs the plain Python/numpy
    twin of :func:`run_steps` (:mod:`nlrom.engine`) with the Newmark matrix assembled in full
    and solved by LAPACK every step (:func:`_dense_columns` in place of :func:`_solve_columns`).
    Returns the records (``dte``, ``force``, ``closed``, ``impacts``, ``unconverged``: trial steps
    whose spring laws missed the tolerance; one per ``stride`` steps;
    ``events``: (E, 3) global step of each impact (with its fraction), slot, approach velocity)
    and the number of steps with contact loss on a statically loaded drive pair.
    ``unilateral=False`` (a check of the linear mesh): every drive pair is a spring, its law
    linearised at ``ops.slot_linear_load`` (the static load), also in tension, and every pair
    entering the mesh one; meant for ROMs on the nominal path of contact
    (``[contact] corner_contact_gap_um = 0``), where a tip-corner pair would be a spring across
    its separation."""
    kernel_run = select(run_steps, engine, {_solve_columns: _dense_columns})
    tolerance = LAW_TOLERANCE * max(float(np.max(ops.slot_linear_load)), 1e-300)
    # fresh writable C arrays: a read-only one is another numba type, another compilation
    dt = np.array(dt, dtype=float)
    alpha = np.zeros_like(dt) if alpha is None else np.array(alpha, dtype=float)
    if first % stride or len(dt) % stride:
        raise ValueError(f"first step {first} and step count {len(dt)} must be multiples of the stride {stride}")
    rows, s2 = len(dt) // stride, ops.slots
    if brake_torque is None:
        brake_torque = ops.torque * ops.gear_ratio
    brake_torque = np.broadcast_to(np.asarray(brake_torque, dtype=float), dt.shape).copy()
    records = Records(
        np.zeros(rows),
        np.zeros((rows, s2)),
        np.zeros((rows, s2), dtype=np.bool_),
        np.zeros(rows, dtype=np.int64),
        np.zeros(rows, dtype=np.int64),
        np.zeros((max(64, 4 * rows), 3)),
    )
    loss = kernel_run(
        KernelOperators.of(ops),
        Steps(first, dt, alpha, brake_torque, substeps, stride, float(restitution), advance, unilateral, tolerance),
        state,
        records,
    )
    out = records._asdict()
    out["events"] = records.events[: min(int(records.impacts.sum()), len(records.events))]
    return out, int(loss)
