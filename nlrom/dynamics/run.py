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

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from nlrom import __version__
from nlrom.case import Case, NlromInputError
from nlrom.dynamics.operators import StepperOperators, gear_brake_torque, stepper_operators
from nlrom.dynamics.stepper import run_steps
from nlrom.reduction.rom import CoupledROM

RESULT_FORMAT_VERSION = 1


class RunDiverged(NlromInputError):
    """The state blew up (time step, stiffness or input out of any sensible range)."""


@dataclass(frozen=True)
class Manoeuvre:
    speed_start: float  #: pinion rad/s
    speed_end: float
    duration: float

    @property
    def acceleration(self) -> float:
        return (self.speed_end - self.speed_start) / self.duration

    def total_angle(self) -> float:
        return self.speed_start * self.duration + 0.5 * self.acceleration * self.duration ** 2

    def time_at_angle(self, angle):
        """t(theta) of the ramp (exact); theta / Omega_0 at constant speed."""
        angle = np.asarray(angle, dtype=float)
        if abs(self.acceleration) < 1e-12:
            return angle / self.speed_start
        return (np.sqrt(self.speed_start ** 2 + 2 * self.acceleration * angle) - self.speed_start) / self.acceleration


def manoeuvre_from_case(case: Case, duration: float | None = None) -> Manoeuvre:
    m = case.manoeuvre
    if m.speed_start <= 0 or m.speed_end <= 0:
        raise NlromInputError(f"{case.path}: [manoeuvre] speed_start_rpm / speed_end_rpm: the NL-ROM steps in pinion "
                              "angle; allowed: speeds > 0")
    return Manoeuvre(m.speed_start, m.speed_end, duration or m.duration)


def run_settings(case: Case) -> dict:
    """Rayleigh damping of the bodies and the mesh damping ratio from the case."""
    return {"rayleigh": (case.dynamics.rayleigh_mass, case.dynamics.rayleigh_stiffness),
            "mesh_damping_ratio": case.dynamics.mesh_damping_ratio}


def _create(path: Path, case: Case, rom: CoupledROM, ops: StepperOperators, manoeuvre: Manoeuvre, total: int):
    f = h5py.File(path, "w")
    f.attrs.update(format_version=RESULT_FORMAT_VERSION, nlrom_version=__version__, case_name=case.name,
                   case_hash=case.inputs_hash, rom_hash=rom.inputs_hash, torque_Nm=ops.torque,
                   speed_start_rpm=manoeuvre.speed_start * 30 / math.pi, speed_end_rpm=manoeuvre.speed_end * 30 / math.pi,
                   duration_s=manoeuvre.duration, positions=ops.positions, total_steps=total, steps_done=0,
                   status="running", wall_s=0.0, pinion_teeth=case.pinion.teeth, gear_teeth=case.gear.teeth,
                   backlash_line_of_action_um=rom.backlash_line_of_action * 1e6)
    f.attrs["case_toml"] = Path(case.path).read_text() if Path(case.path).exists() else ""
    s2 = ops.slots
    chunk = (min(total, 65536),)
    for name, dtype in (("time_s", "f8"), ("pinion_angle_rad", "f8"), ("speed_rpm", "f8"), ("dte_m", "f8"),
                        ("ste_m", "f8"), ("position", "i4"), ("impacts", "i2")):
        f.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=chunk)
    f.create_dataset("contact_force_N", shape=(0, s2), maxshape=(None, s2), dtype="f4", chunks=chunk + (s2,))
    f.create_dataset("contact_closed", shape=(0, s2), maxshape=(None, s2), dtype="i1", chunks=chunk + (s2,))
    n = ops.eigenvalues.shape[1]
    for name in ("u", "v", "a"):
        f.create_dataset(f"checkpoint/{name}", shape=(n,), dtype="f8")
    f.create_dataset("checkpoint/active", shape=(s2,), dtype="i1")
    f.attrs["contact_loss_steps"] = 0
    return f


def _append(f, data: dict) -> None:
    for name, values in data.items():
        ds = f[name]
        start = ds.shape[0]
        ds.resize(start + len(values), axis=0)
        ds[start:] = values


def static_state(ops: StepperOperators, position: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Modal displacements of the static equilibrium at a position (drive slots closed)."""
    z = position
    drive = np.flatnonzero(ops.slot_exists[z][: ops.slots // 2])
    u_s, k = ops.slot_vectors[z][:, drive], ops.slot_stiffness[z][drive]
    stiffness = np.diag(ops.eigenvalues[z]) + (u_s * k) @ u_s.T
    eta = np.linalg.solve(stiffness, gear_brake_torque(ops) * ops.brake[z])
    active = np.zeros(ops.slots, dtype=bool)
    active[drive] = True
    return eta, active


def simulate(case: Case, rom: CoupledROM, torque: float, output: Path | str, manoeuvre: Manoeuvre | None = None,
             resume: bool = False, force: bool = False, progress: bool = True, restitution: float | None = None) -> Path:
    """Run one speed-up at pinion torque ``torque`` and write the HDF5 result ``output``."""
    output = Path(output)
    partial = output.with_name(output.name + ".partial")
    if output.exists() and not force and not resume:
        raise NlromInputError(f"-o {output}: a finished result exists; use --force to overwrite it")
    if torque <= 0:
        raise NlromInputError(f"--torque = {torque:g}: allowed: positive values (N m)")
    manoeuvre = manoeuvre or manoeuvre_from_case(case)
    settings = run_settings(case)
    ops = stepper_operators(rom, torque, settings["rayleigh"], settings["mesh_damping_ratio"])
    e = case.contact.restitution_coefficient if restitution is None else restitution
    n_pos = ops.positions
    dtheta = 2 * math.pi / (case.pinion.teeth * n_pos)
    total = int(manoeuvre.total_angle() / dtheta)
    output.parent.mkdir(parents=True, exist_ok=True)
    if resume and partial.exists():
        f = h5py.File(partial, "a")
        done = int(f.attrs["steps_done"])
        for name, ds in f.items():  # drop rows written after the last checkpoint
            if isinstance(ds, h5py.Dataset) and ds.maxshape[0] is None and ds.shape[0] > done:
                ds.resize(done, axis=0)
        u, v, a = (f[f"checkpoint/{k}"][()] for k in ("u", "v", "a"))
        active = f["checkpoint/active"][()].astype(bool)
    else:
        if output.exists():
            output.unlink()
        f = _create(partial, case, rom, ops, manoeuvre, total)
        done = 0
        u, active = static_state(ops, 0)
        v, a = np.zeros_like(u), np.zeros_like(u)
    chunk = case.pinion.teeth * n_pos  # one pinion revolution
    start_wall = time.perf_counter()
    wall_before = float(f.attrs["wall_s"])
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total // n_pos, initial=done // n_pos, unit="mesh cycle", dynamic_ncols=True)
    try:
        while done < total:
            count = min(chunk, total - done)
            steps = np.arange(done, done + count)
            angles = np.append(steps, done + count) * dtheta
            times = manoeuvre.time_at_angle(angles)
            dt = np.diff(times)
            positions = (steps % n_pos).astype(np.int64)
            alpha = np.full(count, manoeuvre.acceleration)
            out = {"dte": np.zeros(count), "force": np.zeros((count, ops.slots)),
                   "closed": np.zeros((count, ops.slots), dtype=np.bool_), "impacts": np.zeros(count, dtype=np.int64)}
            loss = run_steps(positions, dt, alpha, ops.eigenvalues, ops.modal_damping, ops.slot_vectors,
                             ops.slot_stiffness, ops.slot_damping, ops.slot_gap, ops.slot_exists, ops.brake,
                             ops.inertia_pinion, ops.inertia_gear, ops.transfer, ops.transfer_displacement,
                             ops.dte_row,
                             gear_brake_torque(ops), ops.gear_ratio, e, True, True, False,
                             u, v, a, active, out["dte"], out["force"], out["closed"], out["impacts"])
            speed = manoeuvre.speed_start + manoeuvre.acceleration * times[1:]
            _append(f, {"time_s": times[1:], "pinion_angle_rad": angles[1:], "speed_rpm": speed * 30 / math.pi,
                        "dte_m": out["dte"], "ste_m": ops.ste[(positions + 1) % n_pos],
                        "position": positions, "impacts": out["impacts"], "contact_force_N": out["force"],
                        "contact_closed": out["closed"]})
            done += count
            bad = not np.all(np.isfinite(out["dte"])) or np.abs(out["dte"]).max() > 100 * max(
                rom.backlash_line_of_action, 1e-6)
            for name, value in (("u", u), ("v", v), ("a", a)):
                f[f"checkpoint/{name}"][...] = value
            f["checkpoint/active"][...] = active
            f.attrs["steps_done"] = done
            f.attrs["contact_loss_steps"] = int(f.attrs["contact_loss_steps"]) + int(loss)
            f.attrs["wall_s"] = wall_before + time.perf_counter() - start_wall
            if bad:
                f.attrs["status"] = "diverged"
                f.flush()
                raise RunDiverged(f"the run diverged at t = {times[-1]:.4f} s, {speed[-1] * 30 / math.pi:.0f} rpm "
                                  f"(DTE not finite or beyond 100 x the backlash); kept {partial}")
            f.flush()
            if bar is not None:
                bar.update(count // n_pos)
                bar.set_postfix(rpm=f"{speed[-1] * 30 / math.pi:.0f}")
        f.attrs["status"] = "complete"
        f.close()
        os.replace(partial, output)
    finally:
        if bar is not None:
            bar.close()
        if f.id.valid:
            f.close()
    return output
