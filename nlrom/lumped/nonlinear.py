"""Bifurcation diagrams, Poincare sections, largest-Lyapunov sweeps and maximum-amplitude
clouds over the non-dimensional mesh frequency Omega_h ([Friction-5DOF]).

A *periodic system* is anything with the small interface of :class:`ClearanceSystem` and
:class:`PairSystem`: ``period(omega)``, ``initial_state()``, ``advance(state, t0, duration,
omega)`` and ``trace(state, t0, periods, omega)``, the last returning the observable at every
step and the state at each period start. Each sweep point is an independent run that starts
from ``initial_state()`` ([Friction-5DOF] integrates from fixed initial conditions at every Omega_h),
so the sweeps go to :func:`nlrom.lumped.parallel.parallel_map`.

* **Poincare section**: the observable (DTE) sampled once per excitation (mesh) period,
  t_k = t_0 + k T, after ``transient_periods``. A period-n motion gives n distinct points;
  chaotic or quasi-periodic motion gives as many points as periods sampled.
  ``distinct_points`` counts clusters with a tolerance of ``1e-4`` of the observable's
  peak-to-peak over the sampled window (plus an absolute floor), i.e. the periodicity.
* **Amplitude**: half the peak-to-peak of the observable over the sampled window, at every
  step ([Friction-5DOF]'s "maximum amplitude" of the torsional displacement; nlrom takes the
  oscillation amplitude so that the static deflection does not dominate the colour scale).
* **Largest Lyapunov exponent** by Benettin's renormalisation
  (:func:`nlrom.lumped.lyapunov.largest_lyapunov_exponent`), one interval per period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from nlrom.lumped.parallel import DEFAULT_WORKERS, parallel_map


@dataclass(frozen=True)
class ClearanceSystem:
    """Kahraman-Singh clearance oscillator (:mod:`nlrom.lumped.clearance`), time tau = omega_n t,
    x = DTE / b; Omega_h = Omega (excitation over natural frequency). Exponents per unit tau.

    The forcing amplitude is F_a(Omega) = ``force_amplitude`` + ``error_amplitude`` Omega^2:
    a static transmission error e(tau) = e_a cos(Omega tau) in the torsional equation
    m_e x'' + k g(x - e) ... is moved to the right-hand side by the relative coordinate
    x - e, which leaves -m_e e'' = m_e e_a Omega^2 cos(Omega tau), i.e. [Friction-5DOF]'s
    f_aT Omega_h^2 cos(Omega_h tau) with f_aT = e_a / b. With the paper's k_k, f_m, f_aT and
    zeta this is the torsional equation of [Friction-5DOF]'s 5-DOF model without friction and without
    the transverse and axial coupling."""

    zeta: float = 0.05
    mean_force: float = 0.1
    force_amplitude: float = 0.1
    stiffness_modulation: float = 0.0
    error_amplitude: float = 0.0
    steps_per_period: int = 200
    time_unit: str = "1 / (omega_n t)"
    observable: str = "x = DTE / b"

    def params(self, omega: float) -> np.ndarray:
        from nlrom.lumped.clearance import clearance_parameters

        return clearance_parameters(
            self.zeta,
            self.mean_force,
            self.force_amplitude + self.error_amplitude * omega**2,
            omega,
            self.stiffness_modulation,
        )

    def with_fluctuation(self, fluctuation: float) -> "ClearanceSystem":
        return replace(self, stiffness_modulation=fluctuation)

    def period(self, omega: float) -> float:
        return 2 * math.pi / omega

    def initial_state(self) -> np.ndarray:
        return np.array([1.0 + self.mean_force, 0.0])

    def settle_periods(self, omega: float) -> int:
        return 0

    def weights(self, omega: float) -> np.ndarray:
        return np.ones(2)

    def _run(self, state, t0, n_steps, omega):
        from nlrom.lumped.clearance import integrate_clearance

        out = np.empty((n_steps + 1, 2))
        integrate_clearance(
            float(state[0]),
            float(state[1]),
            t0,
            self.period(omega) / self.steps_per_period,
            n_steps,
            self.params(omega),
            out,
        )
        return out

    def advance(self, state, t0, duration, omega):
        n = int(round(duration / self.period(omega) * self.steps_per_period))
        return self._run(state, t0, n, omega)[-1].copy()

    def trace(self, state, t0, periods, omega):
        out = self._run(state, t0, periods * self.steps_per_period, omega)
        return out[:, 0], out[:: self.steps_per_period]


@dataclass(frozen=True)
class PairSystem:
    """The lumped pair of :mod:`nlrom.lumped.model` at constant speed, with whatever the case
    switches on ([Friction-5DOF]'s friction and STE make it the 5-DOF model). Omega_h = f_mesh / f_ref,
    f_ref the natural frequency of the mode with the largest mesh strain-energy share
    (:func:`nlrom.lumped.rms_map.mesh_mode_shares`); the pinion speed is 2 pi f_ref Omega_h / z_p.
    Observable: lambda (m). Exponents in 1/s."""

    model: object
    reference_frequency: float
    steps_per_period: int
    decay_rate: float = 0.0  #: slowest decay rate sigma of the linearised system (1/s); 0: not used
    settle_decay: float = 8.0
    time_unit: str = "1/s"
    observable: str = "DTE lambda (m)"

    @classmethod
    def of(cls, model, steps_per_period: int = 64, omega_max: float = 2.5) -> "PairSystem":
        """Reference frequency from the model; steps per mesh period such that the highest
        natural frequency gets at least 16 steps at ``omega_max`` (and ``steps_per_period``)."""
        from nlrom.lumped.rms_map import mesh_mode_shares, slowest_decay_rate

        frequencies, shares = mesh_mode_shares(model)
        f_ref = float(frequencies[int(np.argmax(shares))])
        steps = max(steps_per_period, int(math.ceil(16 * frequencies.max() / (f_ref * min(omega_max, 1.0)))))
        return cls(model, f_ref, steps, decay_rate=slowest_decay_rate(model))

    def settle_periods(self, omega: float) -> int:
        """Periods for the slowest free transient to fall by exp(-settle_decay) (the bearing
        modes are lightly damped and far below the mesh frequency)."""
        if not self.decay_rate > 0:
            return 0
        return int(math.ceil(self.settle_decay / self.decay_rate / self.period(omega)))

    def with_fluctuation(self, fluctuation: float) -> "PairSystem":
        """k(phi) = k_m (1 + k_k cos phi) on both flanks ([Friction-5DOF]'s stiffness law)."""
        from nlrom.stiffness.series import MeshStiffness

        k = self.model.drive_stiffness.mean
        law = MeshStiffness(k, (fluctuation * k,), (0.0,), f"k_m (1 + {fluctuation:g} cos phi)")
        return replace(self, model=self.model.with_changes(drive_stiffness=law, back_stiffness=law))

    def speed(self, omega: float) -> float:
        return 2 * math.pi * self.reference_frequency * omega / self.model.pinion_teeth

    def period(self, omega: float) -> float:
        return 1.0 / (self.reference_frequency * omega)

    def initial_state(self) -> np.ndarray:
        return self.model.static_state()

    def weights(self, omega: float) -> np.ndarray:
        from nlrom.lumped.lyapunov import gear_pair_weights

        return gear_pair_weights(self.model, self.speed(omega))

    def _simulate(self, state, t0, periods, omega, record_every):
        from nlrom.lumped.model import simulate

        speed = self.speed(omega)
        dt = self.period(omega) / self.steps_per_period
        return simulate(
            self.model,
            periods * self.period(omega),
            dt,
            speed_start=speed,
            state0=state,
            record_every=record_every,
            phase_start=self.model.pinion_teeth * speed * t0,
        )

    def advance(self, state, t0, duration, omega):
        periods = duration / self.period(omega)
        steps = int(round(periods * self.steps_per_period))
        return self._simulate(state, t0, periods, omega, steps).state[-1].copy()

    def trace(self, state, t0, periods, omega):
        result = self._simulate(state, t0, periods, omega, 1)
        return result.dte, result.state[:: self.steps_per_period]


def distinct_points(section: np.ndarray, scale: float, relative: float = 1e-4, floor: float = 1e-12) -> int:
    """Number of clusters of the 1-D section values (gap > tolerance splits a cluster)."""
    values = np.sort(np.asarray(section, float))
    tolerance = max(relative * scale, floor)
    return int(1 + np.count_nonzero(np.diff(values) > tolerance))


@dataclass(frozen=True)
class SweepPoint:
    system: object
    omega: float
    transient_periods: int
    sample_periods: int
    lyapunov_intervals: int = 0


def sweep_point(point: SweepPoint) -> dict:
    """Poincare section, amplitude and (optionally) largest Lyapunov exponent at one Omega_h."""
    from nlrom.lumped.lyapunov import largest_lyapunov_exponent

    system, omega = point.system, point.omega
    period = system.period(omega)
    transient = max(point.transient_periods, system.settle_periods(omega))
    state = system.advance(system.initial_state(), 0.0, transient * period, omega)
    t0 = transient * period
    observable, states = system.trace(state, t0, point.sample_periods, omega)
    section = observable[:: system.steps_per_period][: point.sample_periods]
    spread = float(observable.max() - observable.min())
    out = {
        "omega": omega,
        "section": section,
        "amplitude": 0.5 * spread,
        "maximum": float(observable.max()),
        "distinct_points": distinct_points(section, spread, floor=1e-9 * max(abs(float(observable.mean())), 1e-30)),
    }
    if point.lyapunov_intervals:
        advance = lambda s, t, d: system.advance(s, t, d, omega)  # noqa: E731
        result = largest_lyapunov_exponent(
            advance,
            states[-1],
            period,
            point.lyapunov_intervals,
            weights=system.weights(omega),
            t0=t0 + point.sample_periods * period,
        )
        out["largest_exponent"] = result.exponent
    return out


def _sweep(system, omegas, transient_periods, sample_periods, lyapunov_intervals, workers):
    points = [SweepPoint(system, float(w), transient_periods, sample_periods, lyapunov_intervals) for w in omegas]
    return parallel_map(sweep_point, points, workers)


def bifurcation(
    system, omegas, transient_periods: int = 200, sample_periods: int = 60, workers: int = DEFAULT_WORKERS
) -> dict:
    """Bifurcation diagram: the Poincare section (observable once per period) at each Omega_h."""
    rows = _sweep(system, omegas, transient_periods, sample_periods, 0, workers)
    return {
        "omega": [r["omega"] for r in rows],
        "samples": [r["section"].tolist() for r in rows],
        "distinct_points": [r["distinct_points"] for r in rows],
        "amplitude": [r["amplitude"] for r in rows],
        "observable": system.observable,
        "transient_periods": transient_periods,
        "sample_periods": sample_periods,
    }


def lyapunov_sweep(
    system,
    omegas,
    transient_periods: int = 200,
    intervals: int = 400,
    sample_periods: int = 20,
    workers: int = DEFAULT_WORKERS,
) -> dict:
    """Largest Lyapunov exponent at each Omega_h (one renormalisation per period), with the
    Poincare periodicity beside it."""
    rows = _sweep(system, omegas, transient_periods, sample_periods, intervals, workers)
    return {
        "omega": [r["omega"] for r in rows],
        "largest_exponent": [r["largest_exponent"] for r in rows],
        "distinct_points": [r["distinct_points"] for r in rows],
        "exponent_unit": system.time_unit,
        "intervals": intervals,
    }


def amplitude_cloud(
    system, omegas, fluctuations, transient_periods: int = 150, sample_periods: int = 30, workers: int = DEFAULT_WORKERS
) -> dict:
    """Amplitude over the (Omega_h, stiffness fluctuation k_k) plane: ``amplitude[i][j]`` at
    fluctuation i and Omega_h j."""
    points = [
        SweepPoint(system.with_fluctuation(float(k)), float(w), transient_periods, sample_periods)
        for k in fluctuations
        for w in omegas
    ]
    rows = parallel_map(sweep_point, points, workers)
    n = len(omegas)
    amplitude = [[rows[i * n + j]["amplitude"] for j in range(n)] for i in range(len(fluctuations))]
    periodicity = [[rows[i * n + j]["distinct_points"] for j in range(n)] for i in range(len(fluctuations))]
    return {
        "omega": [float(w) for w in omegas],
        "stiffness_fluctuation": [float(k) for k in fluctuations],
        "amplitude": amplitude,
        "distinct_points": periodicity,
        "observable": system.observable,
        "amplitude_definition": "half peak-to-peak of the observable over the sampled periods",
    }


def torsional_system_from_case(case, torque: float | None = None) -> ClearanceSystem:
    """[Friction-5DOF]'s non-dimensional torsional equation for a case (friction and the transverse
    and axial coupling left out): zeta = ``mesh_damping_ratio``, k_k = |k_1| / k_m (first
    harmonic of the drive stiffness), f_m = F / (k_m b) (``mean_load_ratio``, else from the
    torque and the normal force F = T_p / (R_bp cos(beta_b))), f_aT =
    ``static_error_amplitude_ratio``."""
    from nlrom.errors import NlromInputError
    from nlrom.lumped.model import helical_pair_model

    model = helical_pair_model(case, torque=torque)
    if not model.half_backlash > 0:
        raise NlromInputError(f"{case.path}: [lumped] half_backlash_um: the non-dimensional model needs b > 0")
    k = model.drive_stiffness
    fluctuation = float(k.harmonic_amplitudes[0] / k.mean) if k.harmonics else 0.0
    if case.lumped.mean_load_ratio is not None and torque is None:
        mean_force = case.lumped.mean_load_ratio
    else:
        force = model.pinion_torque / (model.pinion_base_radius * math.cos(model.base_helix_angle))
        mean_force = force / (k.mean * model.half_backlash)
    return ClearanceSystem(
        zeta=case.lumped.mesh_damping_ratio,
        mean_force=mean_force,
        force_amplitude=0.0,
        stiffness_modulation=fluctuation,
        error_amplitude=case.lumped.static_error_amplitude_ratio,
    )
