"""RMS of the line-of-action acceleration vs pinion speed, for several torques ([Du2020]
Figs. 2-7, [Brake-PEM] table).

The monitored quantity is [Du2020]'s relative vibration acceleration along the line of action

    a = cos(beta_b) (y_p'' - y_g'' + q'') + sin(beta_b) (z_p'' - z_g'') = d2 lambda / dt2,

(nlrom uses the base helix angle, see :mod:`nlrom.lumped.model`), taken from the equations of
motion at every step. Each speed is an independent constant-speed run from the static
equilibrium: it settles for ``max(settle_periods mesh periods, settle_decay / sigma)``, with
sigma the smallest decay rate -Re(s) of the linearised damped 6-DOF system (so the free
transient has fallen by exp(-settle_decay)), and the RMS is taken over the next
``measure_periods`` mesh periods, an integer number so that the periodic steady response is
averaged exactly. The time step divides the mesh period into an integer number of steps, at
least ``steps_per_period`` per period of the highest natural frequency and of the mesh.

Resonances: the mesh frequency f_m = z_p n / 60 meets a natural frequency f_i at the speed
60 f_i / z_p; the k-th super-harmonic at 60 f_i / (k z_p). :func:`mesh_mode_shares` gives
each mode's share of mesh strain energy k_m (a . phi)^2 / (phi^T K phi), which says which
modes the mesh excites (the "fundamental natural frequency" of [Du2020] is the mode with the
largest share).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nlrom.lumped.parallel import DEFAULT_WORKERS, parallel_map

RPM = 30.0 / math.pi


def mesh_mode_shares(model) -> tuple[np.ndarray, np.ndarray]:
    """(natural frequencies Hz, mesh strain-energy share) of the linearised 6-DOF modes
    (rigid mode removed), mean mesh stiffness."""
    from scipy.linalg import eigh

    mass, stiffness, _ = model.matrices_6dof()
    values, vectors = eigh(stiffness, mass)
    a = model.mesh_vector()
    shares = np.array(
        [model.drive_stiffness.mean * float(a @ v) ** 2 / float(v @ stiffness @ v) for v in vectors.T[1:]]
    )
    return np.sqrt(np.clip(values[1:], 0, None)) / (2 * math.pi), shares


def slowest_decay_rate(model) -> float:
    """sigma = min over the elastic modes of -Re(s) of the damped linearised system (1/s)."""
    from scipy.linalg import eig

    mass, stiffness, damping = model.matrices_6dof()
    n = mass.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    values = eig(a)[0]
    elastic = values[np.abs(values) > 1.0]
    return float(np.min(-elastic.real))


@dataclass(frozen=True)
class SteadyRun:
    """One constant-speed run (pickled to and from the workers)."""

    model: object
    speed: float  # rad/s
    settle_periods: int = 60
    measure_periods: int = 40
    steps_per_period: int = 40
    settle_decay: float = 8.0
    decay_rate: float = field(default=0.0)  # sigma, precomputed once per model (1/s)


def steady_run(run: SteadyRun):
    """(settling run, measured run) of one constant-speed run; the measured run covers
    ``measure_periods`` whole mesh periods with an integer number of steps per period."""
    from nlrom.lumped.model import simulate

    model, speed = run.model, run.speed
    f_mesh = model.pinion_teeth * speed / (2 * math.pi)
    f_max = float(model.natural_frequencies().max())
    steps = int(math.ceil(run.steps_per_period * max(1.0, f_max / f_mesh)))
    if model.impact_fraction > 0:  # at least 8 steps across the impact pulse
        steps = max(steps, int(math.ceil(8.0 / model.impact_fraction)))
    period = 1.0 / f_mesh
    dt = period / steps
    decay = run.decay_rate or slowest_decay_rate(model)
    settle = max(run.settle_periods, int(math.ceil(run.settle_decay / decay / period)))
    first = simulate(model, settle * period, dt, speed_start=speed, record_every=settle * steps)
    phase = model.pinion_teeth * speed * settle * period
    second = simulate(
        model, run.measure_periods * period, dt, speed_start=speed, state0=first.state[-1], phase_start=phase
    )
    return first, second


def steady_response(run: SteadyRun) -> dict:
    """RMS of d2 lambda/dt2 (m/s^2), half peak-to-peak of lambda (m) and gap-edge crossings of
    one constant-speed run (see the module docstring)."""
    first, second = steady_run(run)
    _, acceleration = second.force_and_acceleration()
    samples = acceleration[1:]  # an integer number of periods, the first record is the last one's twin
    dte = second.dte
    return {
        "rms": float(np.sqrt(np.mean(samples**2))),
        "dte_half_peak_to_peak": 0.5 * float(dte.max() - dte.min()),
        "events": int(first.events + second.events),
        "time_step": second.time_step,
        "gap_fraction": float(np.mean(second.mode != 1)),
    }


@dataclass
class RmsMap:
    speeds_rpm: np.ndarray
    torques: tuple[float, ...]
    rms: dict  # torque -> array (m/s^2)
    dte_half_peak_to_peak: dict
    events: dict
    natural_frequencies: np.ndarray
    mesh_shares: np.ndarray
    excitation: str = "stiffness"
    case_name: str = ""

    def resonance_speeds_rpm(self, orders=(1, 2, 3)) -> dict:
        """{order k: 60 f_i / (k z_p) for every mode i}."""
        z = self.pinion_teeth
        return {k: [float(60 * f / (k * z)) for f in self.natural_frequencies] for k in orders}

    pinion_teeth: int = 0
    impacts: dict = field(default_factory=dict)  # torque -> {duration_fraction, force_per_speed_N_s}

    def summary(self) -> dict:
        key = _torque_key
        out = {
            "speeds_rpm": [float(s) for s in self.speeds_rpm],
            "rms": {key(t): [float(v) for v in self.rms[t]] for t in self.torques},
            "rms_quantity": "RMS of d2 lambda/dt2 along the tooth normal ([Du2020] a), steady state",
            "rms_unit": "m/s^2",
            "peak_speed_rpm": {key(t): float(self.speeds_rpm[int(np.argmax(self.rms[t]))]) for t in self.torques},
            "dte_half_peak_to_peak_um": {
                key(t): [float(v * 1e6) for v in self.dte_half_peak_to_peak[t]] for t in self.torques
            },
            "gap_edge_crossings": {key(t): [int(v) for v in self.events[t]] for t in self.torques},
            "natural_frequencies_Hz": [float(f) for f in self.natural_frequencies],
            "mesh_energy_shares": [float(s) for s in self.mesh_shares],
            "resonance_speeds_rpm": {str(k): v for k, v in self.resonance_speeds_rpm().items()},
            "excitation": self.excitation,
        }
        if self.impacts:
            out["impact"] = {key(t): v for t, v in self.impacts.items()}
        return out


def _torque_key(torque: float) -> str:
    return f"{torque:g}"


def rms_map(
    case,
    speeds_rpm=None,
    torques=None,
    workers: int = DEFAULT_WORKERS,
    settle_periods: int = 60,
    measure_periods: int = 40,
    steps_per_period: int = 40,
    model_for=None,
) -> RmsMap:
    """Steady RMS acceleration over ``speeds_rpm`` (default: 40 speeds over the case's
    manoeuvre range) for each torque (default: the case's ``[manoeuvre] torques_Nm``).

    ``model_for(torque)`` builds the model (default :func:`helical_pair_model` of the case).
    The runs are independent and go to ``workers`` processes (:func:`parallel_map`)."""
    from nlrom.errors import NlromInputError
    from nlrom.lumped.model import helical_pair_model

    if torques is None:
        torques = tuple(case.manoeuvre.torques) or (None,)
    if speeds_rpm is None:
        lo, hi = case.manoeuvre.speed_start * RPM, case.manoeuvre.speed_end * RPM
        lo = max(lo, 0.05 * hi)
        if not hi > lo:
            raise NlromInputError(
                f"{case.path}: [manoeuvre] speed_end_rpm must exceed speed_start_rpm for an "
                "RMS map (or give the speeds)"
            )
        speeds_rpm = np.linspace(lo, hi, 40)
    speeds_rpm = np.asarray(speeds_rpm, float)
    if speeds_rpm.size == 0 or not np.all(speeds_rpm > 0):
        raise NlromInputError("RMS map speeds: allowed: one or more speeds > 0 rpm")
    model_for = model_for or (lambda t: helical_pair_model(case, torque=t))
    models = {t: model_for(t) for t in torques}
    runs = []
    for t in torques:
        sigma = slowest_decay_rate(models[t])
        runs += [
            SteadyRun(models[t], float(s) / RPM, settle_periods, measure_periods, steps_per_period, decay_rate=sigma)
            for s in speeds_rpm
        ]
    results = parallel_map(steady_response, runs, workers)
    n = len(speeds_rpm)
    actual = [models[t].pinion_torque for t in torques]
    rms = {a: np.array([r["rms"] for r in results[i * n : (i + 1) * n]]) for i, a in enumerate(actual)}
    pp = {a: np.array([r["dte_half_peak_to_peak"] for r in results[i * n : (i + 1) * n]]) for i, a in enumerate(actual)}
    events = {a: np.array([r["events"] for r in results[i * n : (i + 1) * n]]) for i, a in enumerate(actual)}
    first = models[torques[0]]
    frequencies, shares = mesh_mode_shares(first)
    return RmsMap(
        speeds_rpm,
        tuple(actual),
        rms,
        pp,
        events,
        frequencies,
        shares,
        excitation=getattr(case.lumped, "excitation", "stiffness"),
        case_name=case.name,
        pinion_teeth=first.pinion_teeth,
        impacts={
            models[t].pinion_torque: {
                "duration_fraction": models[t].impact_fraction,
                "force_per_speed_N_s": models[t].impact_force_per_speed,
            }
            for t in torques
            if models[t].impact_force_per_speed > 0
        },
    )
