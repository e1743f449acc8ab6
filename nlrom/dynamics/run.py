"""Speed-up runs of the NL-ROM: manoeuvre -> steps -> HDF5 result with checkpoints.

One step is one fixed increment of the pinion angle, dtheta = 2 pi / (z_p N); for the linear
ramp Omega(t) = Omega_0 + alpha t the time of pinion angle theta is exact,
t(theta) = (sqrt(Omega_0^2 + 2 alpha theta) - Omega_0) / alpha, so dt_i = t_{i+1} - t_i follows
the speed without drift (constant speed: dt = dtheta / Omega).

The result file is written as ``<file>.partial`` in chunks of one pinion revolution, flushed
with a checkpoint of the state after every chunk, and renamed when the run completes: a run that
dies keeps what it computed and ``resume=True`` continues from the last checkpoint. A diverging
state (NaN or a DTE beyond 100 x the backlash) stops the run with a clear error and keeps the file.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from nlrom import __version__
from nlrom.case import Case
from nlrom.errors import NlromInputError, check_writable
from nlrom.dynamics.operators import (
    StepperOperators,
    at_torque,
    check_table_torque,
    slot_profile_gaps,
    static_state,
    stepper_operators,
)
from nlrom.dynamics.lock import check_no_writer, output_lock
from nlrom.dynamics.stepper import StepperState, integrate, run_steps
from nlrom.io.integrity import inputs_checksum
from nlrom.io.result import (
    RESULT_FORMAT_VERSION,
    append_rows,
    create_result,
    open_partial,
    rewind_to_checkpoint,
    write_checkpoint,
)
from nlrom.reduction.rom import CoupledROM

#: default resolved band of a torque-driven run, in ROM cutoffs: the free pinion's flexible modes
#: (from 26.7 kHz on the demo and hcr_spur pinions) take part in the mesh mode through its hub
#: rotation; with them quasi-static the resonant DTE of the tip-relieved demo at 5 N m is 4x too
#: small, resolved to 60 kHz it is within 2 % of all modes dynamic (docs/dynamics.md)
TORQUE_DRIVE_RESOLVED_FACTOR = 3.0
#: the file is written (rows, impact log, checkpoint) once the revolutions stepped since hold
#: this many steps (about 1.2 s of stepping on hcr_spur_3d, 0.6 s in 2D: what a run that dies
#: loses at most): a write costs about 20 ms, and one per revolution took 20 s of the seed's 2D
#: speed-up (1000 revolutions, 8,000 to 36,000 steps each)
WRITE_STEPS = 65536
#: a constant-speed run settles until the drive pairs' forces of one gear revolution repeat the
#: previous revolution's within this share of the static mesh force T / r_bp at every sample
SETTLE_TOLERANCE = 3e-4


class RunDiverged(RuntimeError):
    """The state blew up (time step, stiffness or input out of any sensible range): a numerical
    failure, not bad input (the CLI exits 3)."""


@dataclass(frozen=True)
class Manoeuvre:
    """Pinion speed Omega(t), piecewise linear through knots (a constant speed or a ramp has
    two), and optionally the pinion torque T(t), linear between the same knots."""

    speed_start: float  #: pinion rad/s
    speed_end: float
    duration: float
    table_times: tuple = ()  #: s, from 0 (a speed table); empty: the ramp start -> end
    table_speeds: tuple = ()  #: rad/s at table_times
    table_torques: tuple = ()  #: N m at table_times; empty: the run's constant torque

    @classmethod
    def from_table(cls, times, speeds, torques=()) -> "Manoeuvre":
        return cls(speeds[0], speeds[-1], times[-1], tuple(times), tuple(speeds), tuple(torques))

    @property
    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        if self.table_times:
            return np.asarray(self.table_times, float), np.asarray(self.table_speeds, float)
        return np.array([0.0, self.duration]), np.array([self.speed_start, self.speed_end])

    @property
    def acceleration(self) -> float:
        """Mean angular acceleration (that of the ramp)."""
        return (self.speed_end - self.speed_start) / self.duration

    @property
    def slowest_speed(self) -> float:
        return float(self.knots[1].min())

    def _segments(self):
        times, speeds = self.knots
        alpha = np.diff(speeds) / np.diff(times)
        angles = np.concatenate([[0.0], np.cumsum(0.5 * (speeds[1:] + speeds[:-1]) * np.diff(times))])
        return times, speeds, alpha, angles

    def total_angle(self) -> float:
        return float(self._segments()[3][-1])

    def acceleration_at(self, time) -> np.ndarray:
        times, _, alpha, _ = self._segments()
        return alpha[np.clip(np.searchsorted(times, time, side="right") - 1, 0, len(alpha) - 1)]

    def speed_at(self, time) -> np.ndarray:
        times, speeds = self.knots
        return np.interp(time, times, speeds)

    def torque_at(self, time) -> np.ndarray | None:
        return np.interp(time, self.table_times, self.table_torques) if self.table_torques else None

    def time_at_angle(self, angle):
        """t(theta), exact on each linear segment: theta - Theta_i = Omega_i tau + alpha_i tau^2 / 2."""
        angle = np.asarray(angle, dtype=float)
        times, speeds, alpha, angles = self._segments()
        i = np.clip(np.searchsorted(angles, angle, side="right") - 1, 0, len(alpha) - 1)
        rest, w, a = angle - angles[i], speeds[i], alpha[i]
        small = np.abs(a) * np.maximum(rest, 0.0) < 1e-12 * w**2
        safe = np.where(small, 1.0, a)
        tau = np.where(small, rest / w, (np.sqrt(np.maximum(w**2 + 2 * a * rest, 0.0)) - w) / safe)
        return times[i] + tau


def manoeuvre_from_case(case: Case, duration: float | None = None) -> Manoeuvre:
    m = case.manoeuvre
    if m.time_table:
        speeds = m.speed_table or np.interp(m.time_table, [0.0, m.time_table[-1]], [m.speed_start, m.speed_end])
        manoeuvre = Manoeuvre.from_table(m.time_table, tuple(speeds), m.torque_table)
    elif m.speed_start <= 0 or m.speed_end <= 0:
        raise NlromInputError(
            f"{case.path}: [manoeuvre] speed_start_rpm / speed_end_rpm: the NL-ROM steps in pinion "
            "angle; allowed: speeds > 0"
        )
    else:
        manoeuvre = Manoeuvre(m.speed_start, m.speed_end, duration or m.duration)
    check_run_length(case, manoeuvre)
    return manoeuvre


def check_run_length(case: Case, manoeuvre: Manoeuvre) -> None:
    """Refuse a manoeuvre of ``case`` that turns the gear less than once: the DTE metrics of its
    report (:func:`nlrom.post.dte.report`) are per gear revolution.

    Raises
    ------
    NlromInputError
        Naming ``[manoeuvre] duration_s`` (or ``time_table_s``), the pinion revolutions it
        turns and, for a constant speed or a ramp, the shortest duration at its speeds.
    """
    ratio = case.gear.teeth / case.pinion.teeth  # pinion revolutions per gear revolution
    needed = ratio * (1 + 1e-9)  # the margin: the last revolution keeps whole records, rounded down
    turned = manoeuvre.total_angle() / (2 * math.pi)
    if turned >= needed:
        return
    low, high = speed_range_rpm(manoeuvre)
    if manoeuvre.table_times:
        given = f"time_table_s ending at {manoeuvre.duration:g} s"
        allowed = f"a table that turns the pinion at least {ratio:.4g} revolutions"
    else:
        shortest = needed * 2 * math.pi / (0.5 * (manoeuvre.speed_start + manoeuvre.speed_end))
        step = 10.0 ** (math.floor(math.log10(shortest)) - 3)  # rounded up to 4 digits
        given = f"duration_s = {manoeuvre.duration:g}"
        allowed = f"duration_s >= {math.ceil(shortest / step) * step:.4g} s at these speeds"
    raise NlromInputError(
        f"{case.path}: [manoeuvre] {given}: the pinion turns {turned:.3g} revolutions at "
        f"{low:.4g}-{high:.4g} rpm, less than one gear revolution ({ratio:.4g} pinion revolutions), over which "
        f"the DTE is reported; allowed: {allowed}"
    )


def run_settings(case: Case) -> dict:
    """Rayleigh damping of the bodies, the mesh damping ratio, the resolved band and the pinion's
    drive from the case."""
    d = case.dynamics
    default = case.rom.cutoff_frequency * (TORQUE_DRIVE_RESOLVED_FACTOR if d.pinion_drive == "torque" else 1.0)
    return {
        "rayleigh": (d.rayleigh_mass, d.rayleigh_stiffness),
        "mesh_damping_ratio": d.mesh_damping_ratio,
        "resolved_frequency": d.resolved_frequency or default,
        "pinion_drive": d.pinion_drive,
        **({"quasi_static_damping": True} if d.quasi_static_damping == "body" else {}),
    }


def run_campbell(case: Case, rom: CoupledROM, torque: float, harmonics: int = 6):
    """Campbell diagram (:mod:`nlrom.dynamics.campbell`) of ``case``'s run at ``torque``: its
    boundary conditions and the speed range of its manoeuvre."""
    from nlrom.dynamics.campbell import campbell_diagram

    return campbell_diagram(
        run_operators(case, rom, torque), speed_range_rpm(manoeuvre_from_case(case)), case.pinion.teeth, harmonics
    )


def speed_range_rpm(manoeuvre: Manoeuvre) -> tuple[float, float]:
    """The lowest and highest pinion speed of a manoeuvre (rpm)."""
    rpm = np.asarray(manoeuvre.knots[1]) * 30 / math.pi
    return float(rpm.min()), float(rpm.max())


def run_operators(case: Case, rom: CoupledROM, torque: float) -> StepperOperators:
    """The stepper's operators for a run of ``case`` at pinion torque ``torque``: its damping,
    resolved band, profile modifications, boundary conditions and drive-line."""
    settings = run_settings(case)
    return _with_model_ste(
        case,
        stepper_operators(
            rom,
            torque,
            settings["rayleigh"],
            settings["mesh_damping_ratio"],
            settings["resolved_frequency"],
            slot_gaps=slot_profile_gaps(case, rom),
            pinion_drive=settings["pinion_drive"],
            driveline=case.driveline,
            quasi_static_damping=settings.get("quasi_static_damping", False),
        ),
    )


@dataclass(frozen=True)
class StepPlan:
    """Angular stepping of a run, one pinion revolution (a chunk of :func:`simulate`) at a time:
    revolution r takes ``substeps[r]`` equal steps per mesh position, ``steps[r]`` steps in all
    (the last revolution may be partial, in whole records), and ``samples`` records per mesh
    cycle in every revolution."""

    positions: int
    pinion_teeth: int
    samples: int
    substeps: tuple[int, ...]
    steps: tuple[int, ...]

    def angle_step(self, r: int) -> float:
        return 2 * math.pi / (self.pinion_teeth * self.positions * self.substeps[r])

    def steps_per_mesh_cycle(self, r: int) -> int:
        return self.positions * self.substeps[r]

    def stride(self, r: int) -> int:
        """Steps per record in revolution r."""
        return self.steps_per_mesh_cycle(r) // self.samples

    @property
    def total(self) -> int:
        return sum(self.steps)

    def records_before(self, revolution: int) -> int:
        """Records written by the revolutions before ``revolution``."""
        return sum(self.steps[r] // self.stride(r) for r in range(revolution))

    @property
    def records(self) -> int:
        return self.records_before(len(self.steps))

    @property
    def samples_per_mesh_cycle(self) -> int:
        return self.samples

    def revolutions_before(self, steps_done: int) -> int:
        """Revolutions that ``steps_done`` steps complete (a checkpoint lies at a revolution's end)."""
        ends = np.cumsum(self.steps)
        done = int(np.searchsorted(ends, steps_done, side="right"))
        if steps_done and ends[done - 1] != steps_done:
            raise ValueError(f"steps_done = {steps_done}: not at the end of a revolution of this plan")
        return done


def step_plan(case: Case, positions: int, manoeuvre: Manoeuvre, resolved_frequency: float) -> StepPlan:
    """Substeps per position of each pinion revolution, so that its slowest step resolves
    ``resolved_frequency`` with [dynamics] steps_per_period steps (dt = dtheta / Omega: a
    revolution at speed Omega needs steps_per_period f_res 2 pi / Omega steps), and at least
    [dynamics] samples_per_mesh_cycle steps per mesh cycle. The step count follows the speed,
    so a speed-up from 1000 to 5000 rpm takes the steps of a constant time step, not five
    times as many at its end. Substeps are multiples of samples / gcd(samples, positions), so
    that every revolution records the same samples per mesh cycle. [dynamics]
    steps_per_position fixes the substeps of every revolution (the record stride then the
    largest divisor of the steps per mesh cycle that keeps the samples)."""
    d = case.dynamics
    teeth, total_angle = case.pinion.teeth, manoeuvre.total_angle()
    revolutions = max(math.ceil(total_angle / (2 * math.pi) - 1e-9), 1)
    if d.steps_per_position:
        per_cycle = positions * d.steps_per_position
        stride = max(
            q
            for q in range(1, per_cycle + 1)
            if per_cycle % q == 0 and per_cycle // q >= min(d.samples_per_mesh_cycle, per_cycle)
        )
        samples, substeps = per_cycle // stride, [d.steps_per_position] * revolutions
    else:
        samples = d.samples_per_mesh_cycle
        multiple = samples // math.gcd(samples, positions)
        substeps = []
        for r in range(revolutions):
            angles = np.linspace(2 * math.pi * r, min(2 * math.pi * (r + 1), total_angle), 5)
            slowest = float(np.min(manoeuvre.speed_at(manoeuvre.time_at_angle(angles))))
            position_rate = slowest / (2 * math.pi) * teeth * positions
            need = max(
                math.ceil(d.steps_per_period * resolved_frequency / position_rate), math.ceil(samples / positions)
            )
            substeps.append(multiple * math.ceil(need / multiple))
    plan = StepPlan(positions, teeth, samples, tuple(substeps), ())
    steps = []
    for r in range(revolutions):
        per_revolution = teeth * plan.steps_per_mesh_cycle(r)
        left = total_angle - 2 * math.pi * r
        count = per_revolution if left >= 2 * math.pi * (1 - 1e-12) else int(left / plan.angle_step(r))
        steps.append(count // plan.stride(r) * plan.stride(r))
    while len(steps) > 1 and not steps[-1]:  # a last sliver shorter than one record
        steps.pop()
    if not any(steps):
        raise NlromInputError(
            f"manoeuvre of {manoeuvre.duration:g} s: the pinion turns {total_angle:.3g} rad, less than one "
            f"record ({plan.stride(0) * plan.angle_step(0):.3g} rad); allowed: a manoeuvre of at least one record "
            f"(one gear revolution, {2 * math.pi * case.gear.teeth / teeth:.4g} rad, for a report)"
        )
    return dataclasses.replace(plan, substeps=tuple(substeps[: len(steps)]), steps=tuple(steps))


def _create(
    path: Path,
    case: Case,
    rom: CoupledROM,
    ops: StepperOperators,
    manoeuvre: Manoeuvre,
    plan: StepPlan,
    total: int,
    resolved_frequency: float,
):
    """A new partial result ``path`` (:func:`nlrom.io.result.create_result`) with the run's
    attributes and fixed datasets."""
    from nlrom.dynamics.campbell import campbell_diagram

    diagram = campbell_diagram(ops, speed_range_rpm(manoeuvre), case.pinion.teeth)
    attrs = dict(
        nlrom_version=__version__,
        case_name=case.name,
        case_hash=case.inputs_hash,
        rom_hash=rom.inputs_hash,
        torque_Nm=max(manoeuvre.table_torques) if manoeuvre.table_torques else ops.torque,
        speed_start_rpm=manoeuvre.speed_start * 30 / math.pi,
        speed_end_rpm=manoeuvre.speed_end * 30 / math.pi,
        duration_s=manoeuvre.duration,
        positions=ops.positions,
        substeps=max(plan.substeps),
        record_stride=plan.stride(0),
        samples_per_mesh_cycle=plan.samples_per_mesh_cycle,
        resolved_frequency_Hz=resolved_frequency,
        dynamic_modes=int(ops.dynamic_modes[0].sum()),
        total_steps=total,
        steps_done=0,
        status="running",
        wall_s=0.0,
        pinion_teeth=case.pinion.teeth,
        gear_teeth=case.gear.teeth,
        backlash_line_of_action_um=rom.backlash_line_of_action * 1e6,
        pinion_drive=ops.pinion_drive,
        base_radius_pinion_m=rom.base_radius_pinion,
        campbell_modes_Hz=diagram.frequencies_Hz.mean(axis=0),
        campbell_participation=diagram.participation,
        base_radius_gear_m=rom.base_radius_gear,
        line_of_action_length_m=line_of_action_length(case),
        masters_per_line=rom.masters_per_line,
        manoeuvre_kind=case.manoeuvre.kind,
    )
    text = Path(case.path).read_text() if Path(case.path).exists() else ""
    fixed = {
        "case_toml": np.array([text.encode()], dtype=f"S{max(len(text.encode()), 1)}"),
        "revolution_substeps": np.asarray(plan.substeps, dtype=np.int64),
    }
    if manoeuvre.table_times:
        fixed["time_table_s"] = np.asarray(manoeuvre.table_times, dtype=float)
        fixed["speed_table_rpm"] = np.asarray(manoeuvre.table_speeds) * 30 / math.pi
    if manoeuvre.table_torques:
        fixed["torque_table_Nm"] = np.asarray(manoeuvre.table_torques, dtype=float)
    fixed["slot_roll_m"] = rom.slot_roll.reshape(ops.positions, -1)  # nan: no pair in the slot
    fixed["slot_static_load_N"] = ops.slot_static_load
    return create_result(path, attrs, fixed, ops.slots, ops.eigenvalues.shape[1], plan.records)


def line_of_action_length(case: Case) -> float:
    """T1 T2 (m): the gear's roll distance of a contact point is this minus the pinion's."""
    from nlrom.geometry import pair_geometry

    return pair_geometry(case).line_of_action_length


def _with_model_ste(case: Case, ops: StepperOperators) -> StepperOperators:
    """With hubs on bearings the static TE of the ROM includes the bearings' deflection along the
    line of action, which the LTCA (bores held) leaves out: the run's STE is then the ROM's own
    static DTE at each position (with held hubs the two agree to 1e-3, tests/test_reduction.py)."""
    if case.rom.hub != "bearing":
        return ops
    ste = np.array([ops.dte_row[z] @ static_state(ops, z)[0] for z in range(ops.positions)])
    return dataclasses.replace(ops, ste=ste)


def run_inputs(
    case: Case, rom: CoupledROM, torque: float, manoeuvre: Manoeuvre, settings: dict, restitution: float, plan: StepPlan
) -> dict:
    """The hashes that make a run: a partial resumes only when every one of them is the same."""
    from nlrom.case import content_hash

    knots = [np.asarray(k).tolist() for k in manoeuvre.knots]
    return {
        "case_hash": case.inputs_hash,
        "rom_hash": rom.inputs_hash,
        "torque_Nm": float(torque),
        "manoeuvre_hash": content_hash({"knots": knots, "torques": list(manoeuvre.table_torques)}),
        "dynamics_hash": content_hash(
            {
                "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.items()},
                "restitution": restitution,
                "plan": dataclasses.asdict(plan),
            }
        ),
        "format_version": RESULT_FORMAT_VERSION,
    }


def check_output_path(output: Path) -> None:
    """Refuse a result path that is a folder, lies where nothing can be written
    (:func:`nlrom.case.check_writable`) or that another nlrom process is writing
    (:func:`nlrom.dynamics.lock.check_no_writer`)."""
    check_writable(output, "-o")
    check_no_writer(output)


def _resume_point(f, plan: StepPlan) -> tuple[int, int, int, StepperState]:
    """Steps and revolutions done, records kept and the state of the partial ``f`` at its last
    checkpoint; the rows written after it are dropped."""
    done = int(f.attrs["steps_done"])
    revolution = plan.revolutions_before(done)
    records = plan.records_before(revolution)
    return done, revolution, records, StepperState(*rewind_to_checkpoint(f, records, revolution))


@dataclass
class _Pending:
    """The rows of the revolutions stepped since the file was last written (:data:`WRITE_STEPS`):
    the records, the impact log and one row per revolution, each a list of arrays per dataset."""

    records: dict = dataclasses.field(default_factory=dict)
    impacts: dict = dataclasses.field(default_factory=dict)
    chunks: dict = dataclasses.field(default_factory=dict)
    steps: int = 0
    loss: int = 0
    unconverged: int = 0

    def add(self, group: dict, rows: dict) -> None:
        for name, values in rows.items():
            group.setdefault(name, []).append(np.asarray(values))


def _write(f, pending: _Pending, state: StepperState, done: int, wall_s: float) -> None:
    """Append the pending rows (records, impact log, revolution rows: three appends), then the
    checkpoint after ``done`` steps and the run's totals, and flush."""
    for group in (pending.records, pending.impacts, pending.chunks):
        append_rows(f, {name: np.concatenate(parts) for name, parts in group.items()})
    write_checkpoint(f, state, done)
    f.attrs["contact_loss_steps"] = int(f.attrs["contact_loss_steps"]) + pending.loss
    f.attrs["spring_law_unconverged_steps"] = int(f.attrs.get("spring_law_unconverged_steps", 0)) + pending.unconverged
    f.attrs["wall_s"] = wall_s
    f.flush()


def _progress_bar(plan: StepPlan, revolution: int):
    """A tqdm bar over the run's mesh cycles, from those of the revolutions done."""
    from tqdm import tqdm

    cycles = [n // plan.steps_per_mesh_cycle(r) for r, n in enumerate(plan.steps)]
    bar = tqdm(total=sum(cycles), initial=sum(cycles[:revolution]), unit="mesh cycle", dynamic_ncols=True)
    bar.cycles = cycles
    if not run_steps.signatures:  # the first chunk also loads or compiles the kernel: no ETA from it
        bar.set_description("loading kernels (compiled on the first run only)")
    return bar


def _advance(bar, revolution: int, rpm: float) -> None:
    """The bar after ``revolution`` revolutions; the rate and ETA start after compiling."""
    if bar.desc:
        bar.set_description("")
        bar.reset(total=sum(bar.cycles))
        bar.initial = bar.n = sum(bar.cycles[:revolution])
        bar.refresh()
    else:
        bar.update(bar.cycles[revolution - 1])
    bar.set_postfix(rpm=f"{rpm:.0f}")


def _start(partial: Path, output: Path, inputs: dict, resume: bool, force: bool, create, plan: StepPlan, ops):
    """The open partial and where its run stands (:func:`_resume_point`): the partial resumed,
    or a new one (``create()``) at the static state of position 0."""
    f = open_partial(partial, inputs, force) if resume and partial.exists() else None
    if f is not None:
        return (f, *_resume_point(f, plan))
    if output.exists() and not force:
        raise NlromInputError(
            f"-o {output}: a finished result exists"
            + ("; there is no partial run to resume" if resume else "")
            + "; use --force to run again (the result is replaced only when the new one is complete)"
        )
    if partial.exists() and not force:
        raise NlromInputError(
            f"-o {output}: a partial run exists ({partial}); use --resume to continue it or --force to start again"
        )
    f = create()
    f.attrs.update(inputs)
    f.attrs["inputs_checksum"] = inputs_checksum(f.attrs)
    u, active = static_state(ops, 0)
    state = StepperState.at_rest(u, active)
    write_checkpoint(f, state, 0)
    return f, 0, 0, 0, state


def settle(
    ops: StepperOperators, state: StepperState, case: Case, rom: CoupledROM, speed: float, plan: StepPlan, e: float
) -> dict:
    """Step whole gear revolutions at the constant pinion speed ``speed`` (rad/s) from ``state``
    (advanced in place, from and back to position 0) until the drive pairs' forces at every
    sample of a revolution repeat the previous revolution's within SETTLE_TOLERANCE of the static
    mesh force T / r_bp, or ``[manoeuvre] settle_gear_revolutions_max`` have passed (then it
    records unsettled, and says so). Returns the settling's figures (the ``settle_*`` attributes
    of the result)."""
    start = time.perf_counter()
    per_revolution = case.gear.teeth * plan.steps_per_mesh_cycle(0)
    dt = np.full(per_revolution, plan.angle_step(0) / speed)
    static = ops.torque / rom.base_radius_pinion
    previous, change, revolutions = None, math.inf, 0
    while revolutions < case.manoeuvre.settle_gear_revolutions_max and change > SETTLE_TOLERANCE:
        out, _ = integrate(ops, state, dt, substeps=plan.substeps[0], stride=plan.stride(0), restitution=e)
        forces = out["force"][:, : ops.slots // 2]
        if previous is not None:
            change = float(np.max(np.abs(forces - previous))) / static
        previous = forces
        revolutions += 1
    return {
        "settle_gear_revolutions": revolutions,
        "settle_s": revolutions * per_revolution * float(dt[0]),
        "settle_change": change,
        "settle_tolerance": SETTLE_TOLERANCE,
        "settled": bool(change <= SETTLE_TOLERANCE),
        "settle_wall_s": time.perf_counter() - start,
    }


class _Revolution(NamedTuple):
    """What :func:`_run_revolution` gives for one pinion revolution."""

    records: dict  #: the record datasets' new rows (time_s, dte_m, ...)
    impacts: dict  #: the impact log's new rows
    steps: int
    loss_steps: int  #: steps with a loaded drive pair open
    unconverged: int  #: trial steps whose spring laws missed the tolerance
    diverged: bool  #: DTE not finite or beyond 100 x the backlash


def _run_revolution(case, rom, ops, state, manoeuvre, plan, revolution, restitution):
    """Integrate pinion revolution ``revolution`` of ``plan`` in place of ``state``. With a
    torque table the springs are re-evaluated at the revolution's mean torque and the brake
    follows each step's. Returns the operators used and the :class:`_Revolution`."""
    count, stride, angle_step = plan.steps[revolution], plan.stride(revolution), plan.angle_step(revolution)
    start_angle = 2 * math.pi * revolution
    steps = np.arange(count + 1)  # of this revolution, which starts at mesh position 0
    times = manoeuvre.time_at_angle(start_angle + steps * angle_step)
    middles = 0.5 * (times[1:] + times[:-1])
    brake = None
    if manoeuvre.table_torques:  # springs at this revolution's torque, the brake at each step's
        chunk_torque = float(manoeuvre.torque_at(middles.mean()))
        if chunk_torque != ops.torque:  # a flat stretch of the table keeps its operators
            ops = _with_model_ste(case, at_torque(ops, rom, chunk_torque))
        brake = manoeuvre.torque_at(middles) * ops.gear_ratio
    out, loss = integrate(
        ops,
        state,
        np.diff(times),
        manoeuvre.acceleration_at(middles),
        substeps=plan.substeps[revolution],
        stride=stride,
        restitution=restitution,
        brake_torque=brake,
    )
    ends = steps[stride::stride]  # the step count at each record
    mesh_position = ends / plan.substeps[revolution]
    records = {
        "time_s": times[ends],
        "pinion_angle_rad": start_angle + ends * angle_step,
        "speed_rpm": manoeuvre.speed_at(times[ends]) * 30 / math.pi,
        "dte_m": out["dte"],
        "ste_m": np.interp(mesh_position % ops.positions, np.arange(ops.positions + 1), np.append(ops.ste, ops.ste[0])),
        "position": (np.floor(mesh_position).astype(np.int64) % ops.positions),
        "impacts": out["impacts"],
        "contact_force_N": out["force"],
        "contact_closed": out["closed"],
    }
    events = out["events"]
    impacts = {
        "impact_time_s": manoeuvre.time_at_angle(start_angle + events[:, 0] * angle_step),
        "impact_slot": events[:, 1].astype(np.int16),
        "impact_approach_m_s": events[:, 2],
        "impact_rebound_m_s": -restitution * events[:, 2],
    }
    bad = not np.all(np.isfinite(out["dte"])) or np.abs(out["dte"]).max() > 100 * max(rom.backlash_line_of_action, 1e-6)
    return ops, _Revolution(records, impacts, int(count), int(loss), int(out["unconverged"].sum()), bool(bad))


def _settle_into(f, ops, state, case, rom, manoeuvre, plan, restitution, progress) -> None:
    """:func:`settle` the state at the manoeuvre's constant speed and checkpoint it into the
    result ``f`` with the settling's attributes."""
    if progress:
        print(
            f"settling at {manoeuvre.speed_start * 30 / math.pi:.0f} rpm (gear revolutions until the tooth loads repeat)"
        )
    f.attrs.update(settle(ops, state, case, rom, manoeuvre.speed_start, plan, restitution))
    write_checkpoint(f, state, 0)
    f.flush()


def simulate(
    case: Case,
    rom: CoupledROM,
    torque: float | None,
    output: Path | str,
    manoeuvre: Manoeuvre | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
    restitution: float | None = None,
    settled: bool | None = None,
) -> Path:
    """Run one manoeuvre at pinion torque ``torque`` (None: the manoeuvre's torque table) and
    write the HDF5 result ``output``, holding its lock (:func:`nlrom.dynamics.lock.output_lock`)
    from before any file is touched until the result is renamed. With a torque table the brake
    follows T(t) step by step and the contact springs and dashpots are re-evaluated at each
    pinion revolution's torque. ``settled`` (default: a ``[manoeuvre] kind = "constant"`` case):
    at constant speed, :func:`settle` first and record from the settled state."""
    output = Path(output)
    partial = output.with_name(output.name + ".partial")
    manoeuvre = manoeuvre or manoeuvre_from_case(case)
    if settled is None:
        settled = case.manoeuvre.kind == "constant"
    constant = not manoeuvre.table_times and manoeuvre.speed_start == manoeuvre.speed_end
    if settled and not constant:
        raise NlromInputError(
            "[manoeuvre] kind = 'constant': settling needs one constant speed; allowed: speed_end_rpm equal "
            "to speed_start_rpm and no time_table_s"
        )
    if manoeuvre.table_torques:
        torque = float(manoeuvre.torque_at(0.0))
    elif torque is None or not math.isfinite(torque) or torque <= 0:
        raise NlromInputError(f"--torque = {torque}: allowed: positive values (N m), or a [manoeuvre] torque_table_Nm")
    for t in manoeuvre.table_torques:  # the springs follow the table: all of it inside the ROM's torques
        check_table_torque(rom, t)
    settings = run_settings(case)
    ops = run_operators(case, rom, torque)
    e = case.contact.restitution_coefficient if restitution is None else restitution
    plan = step_plan(case, ops.positions, manoeuvre, settings["resolved_frequency"])
    inputs = run_inputs(case, rom, torque, manoeuvre, settings, e, plan)
    check_output_path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    with output_lock(output):
        f, done, revolution, records, state = _start(
            partial,
            output,
            inputs,
            resume,
            force,
            lambda: _create(partial, case, rom, ops, manoeuvre, plan, plan.total, settings["resolved_frequency"]),
            plan,
            ops,
        )
        if settled and done == 0 and "settle_gear_revolutions" not in f.attrs:
            _settle_into(f, ops, state, case, rom, manoeuvre, plan, e, progress)
        start_wall, wall_before = time.perf_counter(), float(f.attrs["wall_s"])
        bar = _progress_bar(plan, revolution) if progress else None
        pending = _Pending()
        try:
            while revolution < len(plan.steps):
                ops, chunk = _run_revolution(case, rom, ops, state, manoeuvre, plan, revolution, e)
                pending.add(pending.records, chunk.records)
                pending.add(pending.impacts, chunk.impacts)
                done += chunk.steps
                records += len(chunk.records["time_s"])
                revolution += 1
                pending.add(
                    pending.chunks,
                    {"chunk_end_step": [done], "chunk_end_record": [records], "chunk_loss_steps": [chunk.loss_steps]},
                )
                pending.steps += chunk.steps
                pending.loss += chunk.loss_steps
                pending.unconverged += chunk.unconverged
                if chunk.diverged or pending.steps >= WRITE_STEPS or revolution == len(plan.steps):
                    _write(f, pending, state, done, wall_before + time.perf_counter() - start_wall)
                    pending = _Pending()
                if chunk.diverged:
                    f.attrs["status"] = "diverged"
                    f.flush()
                    raise RunDiverged(
                        f"the run diverged at t = {chunk.records['time_s'][-1]:.4f} s, "
                        f"{chunk.records['speed_rpm'][-1]:.0f} rpm "
                        f"(DTE not finite or beyond 100 x the backlash); kept {partial}. Change "
                        "[dynamics] steps_per_period (more steps), mesh_damping_ratio or resolved_frequency_Hz "
                        "and run with --force"
                    )
                if bar is not None:
                    _advance(bar, revolution, chunk.records["speed_rpm"][-1])
            f.attrs["status"] = "complete"
            f.close()
            os.replace(partial, output)
        finally:
            if bar is not None:
                bar.close()
            if f.id.valid:
                f.close()
    return output
