"""6-DOF bending-torsion-axial helical gear pair with backlash and back-side stiffness.

Coordinates ([Backside-6DOF]): y (along the line of action in the transverse plane), z (axial) and
theta (rotation) of the pinion (p) and the gear (g). Derivation (D'Alembert, checked against
[Backside-6DOF], [Du2020] and [Brake-PEM], which print the same system):

* The normal tooth force F lies in the plane of action, perpendicular to the contact lines,
  which are inclined at the **base** helix angle beta_b in that plane. Its transverse component
  (along y, moment arm R = base radius) is F cos(beta_b), its axial component F sin(beta_b).
  The papers write "beta" for the helix angle; the reference helix angle would tilt the force
  out of the plane of action, so nlrom uses beta_b (9.297 deg instead of 9.9 deg for [Backside-6DOF]).
* The relative normal displacement of the flanks (the DTE along the tooth normal) is
  lambda = cos(beta_b)(y_p - y_g + R_p theta_p - R_g theta_g) + sin(beta_b)(z_p - z_g),
  with the axial axis oriented so that the hand of the helix gives the + sign.
  Potential V = 1/2 k lambda^2 gives the generalised forces -F dlambda/dq, i.e.

      m_p y_p'' + c_py y_p' + k_py y_p = -F cos(beta_b)     m_g y_g'' + ... = +F cos(beta_b)
      m_p z_p'' + c_pz z_p' + k_pz z_p = -F sin(beta_b)     m_g z_g'' + ... = +F sin(beta_b)
      I_p theta_p'' = T_p - R_p F cos(beta_b)               I_g theta_g'' = R_g F cos(beta_b) - T_g

  with F = k(lambda, phi) f(lambda) + c_m lambda' in contact and F = 0 in the gap ([Backside-6DOF]'s
  backlash function f; [Backside-6DOF] leaves c_m lambda' active in the gap, which would transmit a
  force through separated teeth: nlrom switches the mesh damping off in the gap).
* **Rigid-body rotation.** R_g I_p theta_p'' + R_p I_g theta_g'' = R_g T_p - R_p T_g does not
  contain F: the mean rotation decouples exactly. The manoeuvre prescribes it (pinion speed
  Omega_0 + alpha t, so the motor torque is T_p = T_g R_p/R_g + (I_p + I_g R_p^2/R_g^2) alpha);
  the vibratory part is carried by the single relative coordinate x = R_p theta_p - R_g theta_g
  ([Du2020]'s and [Brake-PEM]'s q), which gives

      m_e x'' = F_load - F cos(beta_b),   m_e = I_p I_g / (I_p R_g^2 + I_g R_p^2),
      F_load = T_g / R_g + I_g alpha R_p / R_g^2,

  the last term being the force that accelerates the gear. Angles never grow in the state,
  so nothing drifts; the individual vibratory rotations follow from
  theta_p = m_e R_p x / I_p, theta_g = -m_e R_g x / I_g.
* Mesh phase phi = z_p (Omega_0 t + alpha t^2 / 2), the exact integral of the mesh frequency
  (taken from the prescribed rotation; the vibratory rotation is micro-radians).
* Damping: bearings c = 2 zeta_b sqrt(k m) per direction; mesh c_m = 2 zeta_m sqrt(k_m m_e) /
  cos(beta_b), the [Du2020] formula with the torsional mode's stiffness k_m cos^2(beta_b), so
  that the purely torsional mode has exactly the damping ratio zeta_m.
* Defaults: masses and inertias of solid cylinders of the pitch circle, face width and density
  (m = rho pi r^2 b, I = m r^2 / 2) unless ``[lumped]`` gives them; the bearing stiffness of a
  body is its total support stiffness in that direction ([Backside-6DOF]'s k_y1 + k_y2); the half
  backlash b along the tooth normal is j_bt cos(beta_b) / 2 (j_bt the transverse backlash on
  the line of action from the geometry) unless ``[lumped] half_backlash_um`` is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from nlrom.case import Case, study_torques
from nlrom.errors import NlromInputError
from nlrom.engine import select
from nlrom.geometry import pair_geometry
from nlrom.lumped import kernels as K
from nlrom.lumped.friction import with_friction
from nlrom.lumped.impact import with_excitation
from nlrom.lumped.stiffness import mesh_stiffness_from_case
from nlrom.stiffness.series import MeshStiffness


@dataclass(frozen=True)
class HelicalPairModel:
    """Parameters of the 6-DOF pair, SI. Stiffness k1 (drive) and k2 (back) along the normal."""

    pinion_mass: float
    gear_mass: float
    pinion_inertia: float
    gear_inertia: float
    pinion_base_radius: float
    gear_base_radius: float
    base_helix_angle: float
    half_backlash: float
    pinion_teeth: int
    pinion_radial_stiffness: float
    pinion_axial_stiffness: float
    gear_radial_stiffness: float
    gear_axial_stiffness: float
    bearing_damping_ratio: float
    mesh_damping_ratio: float
    drive_stiffness: MeshStiffness
    back_stiffness: MeshStiffness
    pinion_torque: float
    name: str = field(default="", compare=False)
    impact_force_per_speed: float = 0.0  #: F_s / Omega_p of the mesh-in impact (N s/rad), 0: off
    impact_fraction: float = 0.0  #: impact duration over the mesh period, Delta tau
    static_error_amplitude: float = 0.0  #: e_a of the STE excitation e = e_a cos(phi), normal (m)
    friction_scale: float = 0.0  #: multiplies Buckingham's mu(V); 0: no tooth friction
    contact_ratio: float = 0.0  #: transverse contact ratio (friction pairs)
    path_start: float = 0.0  #: start of active contact from T1 along the line of action (m)
    base_pitch: float = 0.0  #: transverse base pitch (m)
    line_of_action_length: float = 0.0  #: T1 T2 (m)

    @property
    def equivalent_mass(self) -> float:
        """m_e = I_p I_g / (I_p R_g^2 + I_g R_p^2) ([Du2020])."""
        ip, ig, rp, rg = self.pinion_inertia, self.gear_inertia, self.pinion_base_radius, self.gear_base_radius
        return ip * ig / (ip * rg**2 + ig * rp**2)

    @property
    def mesh_damping(self) -> float:
        return (
            2
            * self.mesh_damping_ratio
            * math.sqrt(self.drive_stiffness.mean * self.equivalent_mass)
            / math.cos(self.base_helix_angle)
        )

    def bearing_damping(self) -> tuple[float, float, float, float]:
        """(c_py, c_pz, c_gy, c_gz) = 2 zeta_b sqrt(k m)."""
        z = self.bearing_damping_ratio
        return (
            2 * z * math.sqrt(self.pinion_radial_stiffness * self.pinion_mass),
            2 * z * math.sqrt(self.pinion_axial_stiffness * self.pinion_mass),
            2 * z * math.sqrt(self.gear_radial_stiffness * self.gear_mass),
            2 * z * math.sqrt(self.gear_axial_stiffness * self.gear_mass),
        )

    def load_force(self, acceleration: float = 0.0) -> float:
        """F_load = T_p / R_p + I_g alpha R_p / R_g^2 (transverse; gear load T_g = T_p R_g / R_p)."""
        return (
            self.pinion_torque / self.pinion_base_radius
            + self.gear_inertia * acceleration * self.pinion_base_radius / self.gear_base_radius**2
        )

    def parameter_vector(self, speed_start: float, acceleration: float, phase_start: float = 0.0) -> np.ndarray:
        p = np.zeros(K.PARAMETER_COUNT)
        p[K.MASS_PINION], p[K.MASS_GEAR], p[K.EQUIVALENT_MASS] = self.pinion_mass, self.gear_mass, self.equivalent_mass
        p[K.KY_PINION], p[K.KZ_PINION] = self.pinion_radial_stiffness, self.pinion_axial_stiffness
        p[K.KY_GEAR], p[K.KZ_GEAR] = self.gear_radial_stiffness, self.gear_axial_stiffness
        p[K.CY_PINION], p[K.CZ_PINION], p[K.CY_GEAR], p[K.CZ_GEAR] = self.bearing_damping()
        p[K.COS_BETA], p[K.SIN_BETA] = math.cos(self.base_helix_angle), math.sin(self.base_helix_angle)
        p[K.MESH_DAMPING], p[K.HALF_BACKLASH] = self.mesh_damping, self.half_backlash
        p[K.LOAD_FORCE] = self.load_force(acceleration)
        p[K.PINION_TEETH], p[K.SPEED_START], p[K.ACCELERATION] = self.pinion_teeth, speed_start, acceleration
        p[K.PHASE_START] = phase_start
        p[K.IMPACT_FORCE_PER_SPEED], p[K.IMPACT_FRACTION] = self.impact_force_per_speed, self.impact_fraction
        p[K.STE_AMPLITUDE] = self.static_error_amplitude
        if self.friction_scale:
            me = self.equivalent_mass
            p[K.FRICTION_SCALE], p[K.CONTACT_RATIO] = self.friction_scale, self.contact_ratio
            p[K.PATH_START], p[K.BASE_PITCH], p[K.LOA_LENGTH] = (
                self.path_start,
                self.base_pitch,
                self.line_of_action_length,
            )
            p[K.PINION_ARM_FACTOR] = me * self.pinion_base_radius / self.pinion_inertia
            p[K.GEAR_ARM_FACTOR] = me * self.gear_base_radius / self.gear_inertia
            p[K.SPEED_RATIO] = self.pinion_base_radius / self.gear_base_radius
        return p

    def stiffness_rows(self) -> np.ndarray:
        """(2, 1 + 2N) kernel rows: drive k1, back k2."""
        n = max(self.drive_stiffness.harmonics, self.back_stiffness.harmonics, 1)
        return np.vstack([self.drive_stiffness.coefficient_row(n), self.back_stiffness.coefficient_row(n)])

    def mesh_vector(self) -> np.ndarray:
        """d lambda / d q for q = [y_p, z_p, theta_p, y_g, z_g, theta_g]."""
        cb, sb = math.cos(self.base_helix_angle), math.sin(self.base_helix_angle)
        return np.array([cb, sb, self.pinion_base_radius * cb, -cb, -sb, -self.gear_base_radius * cb])

    def matrices_6dof(self, mesh_stiffness: float | None = None):
        """(M, K, C) of the linearised 6-DOF system in q = [y_p, z_p, theta_p, y_g, z_g, theta_g]:
        K = diag(k_py, k_pz, 0, k_gy, k_gz, 0) + k_m a a^T, C likewise with c_m; a = mesh_vector."""
        k_mesh = self.drive_stiffness.mean if mesh_stiffness is None else mesh_stiffness
        a = self.mesh_vector()
        mass = np.diag(
            [self.pinion_mass, self.pinion_mass, self.pinion_inertia, self.gear_mass, self.gear_mass, self.gear_inertia]
        )
        stiffness = np.diag(
            [
                self.pinion_radial_stiffness,
                self.pinion_axial_stiffness,
                0.0,
                self.gear_radial_stiffness,
                self.gear_axial_stiffness,
                0.0,
            ]
        ) + k_mesh * np.outer(a, a)
        c_py, c_pz, c_gy, c_gz = self.bearing_damping()
        damping = np.diag([c_py, c_pz, 0.0, c_gy, c_gz, 0.0]) + self.mesh_damping * np.outer(a, a)
        return mass, stiffness, damping

    def natural_frequencies(self, mesh_stiffness: float | None = None) -> np.ndarray:
        """Undamped natural frequencies (Hz) of the linearised 6-DOF system, rigid mode removed."""
        mass, stiffness, _ = self.matrices_6dof(mesh_stiffness)
        from scipy.linalg import eigh

        eigenvalues = eigh(stiffness, mass, eigvals_only=True)
        return np.sqrt(np.clip(eigenvalues[1:], 0, None)) / (2 * math.pi)

    def static_state(self, acceleration: float = 0.0, phase: float | None = None) -> np.ndarray:
        """Static equilibrium in drive contact (10-state vector) at k1(phase), or at the mean
        stiffness k1m when ``phase`` is None."""
        for name in (
            "pinion_radial_stiffness",
            "pinion_axial_stiffness",
            "gear_radial_stiffness",
            "gear_axial_stiffness",
        ):
            if getattr(self, name) <= 0:
                raise NlromInputError(f"[lumped] {name}_N_per_m = 0: no static position; allowed: > 0")
        cb, sb = math.cos(self.base_helix_angle), math.sin(self.base_helix_angle)
        force = self.load_force(acceleration) / cb
        k = self.drive_stiffness.mean if phase is None else float(self.drive_stiffness.evaluate(phase))
        lam = self.half_backlash + force / k + self.static_error_amplitude * math.cos(phase or 0.0)
        y_p, y_g = -cb * force / self.pinion_radial_stiffness, cb * force / self.gear_radial_stiffness
        z_p, z_g = -sb * force / self.pinion_axial_stiffness, sb * force / self.gear_axial_stiffness
        x = (lam - sb * (z_p - z_g)) / cb - y_p + y_g
        state = np.zeros(K.STATE_SIZE)
        state[:5] = y_p, z_p, y_g, z_g, x
        return state

    def rotations(self, relative_displacement):
        """Vibratory (theta_p, theta_g) of a relative displacement x: theta_p = m_e R_p x / I_p,
        theta_g = -m_e R_g x / I_g (zero vibratory rigid-body rotation)."""
        me = self.equivalent_mass
        x = np.asarray(relative_displacement)
        return (
            me * self.pinion_base_radius * x / self.pinion_inertia,
            -me * self.gear_base_radius * x / self.gear_inertia,
        )

    def with_changes(self, **changes) -> "HelicalPairModel":
        return replace(self, **changes)


def helical_pair_model(
    case: Case,
    torque: float | None = None,
    half_backlash: float | None = None,
    drive: MeshStiffness | None = None,
    back: MeshStiffness | None = None,
    pair=None,
) -> HelicalPairModel:
    """The lumped pair of a case, composed here and nowhere else: stiffness (the case's
    ``stiffness_source`` unless ``drive`` is given; ``back`` defaults to the source's back side,
    or to ``drive``) -> base model (masses, backlash, torque: see the module docstring for every
    default) -> tooth friction and STE (:func:`nlrom.lumped.friction.with_friction`) -> the
    excitation switch with the mesh-in impact (:func:`nlrom.lumped.impact.with_excitation`)."""
    pair = pair or pair_geometry(case)
    if drive is None:
        drive, default_back = mesh_stiffness_from_case(case, pair)
        back = back or default_back
    model = _base_model(case, pair, drive, back or drive, torque, half_backlash)
    lumped = case.lumped
    if lumped.static_error_amplitude_ratio or lumped.tooth_friction != "none":
        model = with_friction(
            model,
            pair,
            friction_scale=1.0 if lumped.tooth_friction == "buckingham" else 0.0,
            static_error_amplitude=lumped.static_error_amplitude_ratio * model.half_backlash,
        )
    if lumped.excitation != "stiffness":
        model = with_excitation(model, case, lumped.excitation, pair)
    return model


def _base_model(
    case: Case, pair, drive: MeshStiffness, back: MeshStiffness, torque: float | None, half_backlash: float | None
) -> HelicalPairModel:
    """The pair without friction, STE or impact."""
    lumped = case.lumped
    rho = case.material.density

    def cylinder(gear, mass, inertia):
        r = gear.pitch_radius
        m = rho * math.pi * r**2 * gear.face_width if mass is None else mass
        return m, (0.5 * m * r**2 if inertia is None else inertia)

    m_p, i_p = cylinder(pair.pinion, lumped.pinion_mass, lumped.pinion_inertia)
    m_g, i_g = cylinder(pair.gear, lumped.gear_mass, lumped.gear_inertia)
    beta_b = pair.pinion.base_helix_angle
    if half_backlash is None:
        half_backlash = (
            lumped.half_backlash
            if lumped.half_backlash is not None
            else pair.backlash_line_of_action * math.cos(beta_b) / 2
        )
    if torque is None and not case.manoeuvre.torques and lumped.mean_load_ratio is not None:
        # [Friction-5DOF]: f_m = F / (k_m b) with F the normal mesh force; T_p = F cos(beta_b) R_bp
        torque = lumped.mean_load_ratio * drive.mean * half_backlash * math.cos(beta_b) * pair.pinion.base_radius
        if not torque > 0:
            raise NlromInputError(
                f"{case.path}: [lumped] mean_load_ratio with a zero half backlash gives no "
                "torque; allowed: half_backlash_um > 0 or [manoeuvre] torques_Nm"
            )
    (torque,) = study_torques(case, torque, purpose="run")
    return HelicalPairModel(
        pinion_mass=m_p,
        gear_mass=m_g,
        pinion_inertia=i_p,
        gear_inertia=i_g,
        pinion_base_radius=pair.pinion.base_radius,
        gear_base_radius=pair.gear.base_radius,
        base_helix_angle=beta_b,
        half_backlash=half_backlash,
        pinion_teeth=case.pinion.teeth,
        pinion_radial_stiffness=lumped.pinion_radial_bearing_stiffness,
        pinion_axial_stiffness=lumped.pinion_axial_bearing_stiffness,
        gear_radial_stiffness=lumped.gear_radial_bearing_stiffness,
        gear_axial_stiffness=lumped.gear_axial_bearing_stiffness,
        bearing_damping_ratio=lumped.bearing_damping_ratio,
        mesh_damping_ratio=lumped.mesh_damping_ratio,
        drive_stiffness=drive,
        back_stiffness=back,
        pinion_torque=torque,
        name=case.name,
    )


@dataclass
class LumpedResult:
    """A time history of the 6-DOF pair (records every ``record_every`` steps)."""

    model: HelicalPairModel
    time: np.ndarray
    state: np.ndarray
    mode: np.ndarray
    events: int
    speed_start: float
    acceleration: float
    time_step: float
    params: np.ndarray = field(repr=False)

    @property
    def dte(self) -> np.ndarray:
        """lambda(t) along the tooth normal (m)."""
        cb, sb = math.cos(self.model.base_helix_angle), math.sin(self.model.base_helix_angle)
        s = self.state
        return cb * (s[:, 0] - s[:, 2] + s[:, 4]) + sb * (s[:, 1] - s[:, 3])

    @property
    def pinion_speed(self) -> np.ndarray:
        """Omega_p(t) = Omega_0 + alpha t (rad/s)."""
        return self.speed_start + self.acceleration * self.time

    def force_and_acceleration(self, engine: str = "numba") -> tuple[np.ndarray, np.ndarray]:
        """Normal mesh force F (N) and d2 lambda/dt2 (m/s^2) at the records."""
        force, acceleration = np.empty(len(self.time)), np.empty(len(self.time))
        select(K.record_forces, engine)(
            self.time, self.state, self.mode, self.params, self.model.stiffness_rows(), force, acceleration
        )
        return force, acceleration


def simulate(
    model: HelicalPairModel,
    duration: float,
    time_step: float,
    speed_start: float = 0.0,
    acceleration: float = 0.0,
    state0: np.ndarray | None = None,
    record_every: int = 1,
    phase_start: float = 0.0,
    engine: str = "numba",
) -> LumpedResult:
    """Integrate the pair for ``duration`` s with fixed steps (pinion speed Omega_0 + alpha t).

    ``state0`` defaults to the static equilibrium at k1(phi_0); ``engine`` is ``'numba'`` or ``'python'``
    (the plain Python twin of the same kernels, :mod:`nlrom.engine`)."""
    if time_step <= 0 or duration <= 0:
        raise NlromInputError(f"time step {time_step:g} s and duration {duration:g} s must be > 0")
    n_steps = int(round(duration / time_step))
    n_records = n_steps // record_every + 1
    params = model.parameter_vector(speed_start, acceleration, phase_start)
    state = model.static_state(acceleration, phase_start) if state0 is None else np.asarray(state0, float).copy()
    out_time, out_state = np.empty(n_records), np.empty((n_records, K.STATE_SIZE))
    out_mode = np.empty(n_records, dtype=np.int64)
    events = select(K.integrate, engine)(
        state, 0.0, time_step, n_steps, record_every, params, model.stiffness_rows(), out_time, out_state, out_mode
    )
    return LumpedResult(model, out_time, out_state, out_mode, int(events), speed_start, acceleration, time_step, params)
