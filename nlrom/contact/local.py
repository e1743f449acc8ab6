"""Local (near-field) contact compliance in series with the FE bodies.

The FE model carries each contact load as a uniform pressure over a flank strip of fixed
half-width c (resolved by the mesh, so the FE result converges under refinement). The real
load is a Hertzian (elliptical) pressure of half-width a << c. The difference of the two
near fields is taken from the elastic half-space in plane strain, where the surface
displacement under a line load is (2 (1 - nu^2) / (pi E)) q ln(R / |x|) (Johnson, Contact
Mechanics, 1985, eq. 2.19b). Weighting each displacement by its own pressure (the measure the
FE uses, which keeps the compliance symmetric) gives per body

    u_mean = (2 (1 - nu^2) / (pi E)) q [ln R - I],
    I_uniform(c) = ln(2c) - 3/2            (mean log distance of two points of [-c, c]),
    I_hertz(a)   = ln(a / 2) - 1/4         (log potential of the semicircle law on [-a, a]),

so the extra approach of the Hertzian contact over the strip load, both bodies together, is

    delta_c(q) = (2 / pi) q sum_k (1 - nu_k^2) / E_k [ln(4 c / a) - 5/4],
    a = sqrt(4 q R* / (pi E*)),  1/E* = sum_k (1 - nu_k^2)/E_k,  1/R* = 1/rho_1 + 1/rho_2,

q the load per unit face width and rho_k the involute radii of curvature (distances from the
base-circle tangent points along the line of action). delta_c -> 0 as q -> 0 and grows like
q ln(1/q): the contact stiffens with load, the load dependence of the mesh stiffness.
Derived here for nlrom; the same logarithmic form as the Weber-Banaschek and Lundberg formulas.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nlrom.engine import kernel


@dataclass(frozen=True)
class LocalLaw:
    """The settings of the local law: strip half-width c and the (common) material."""

    strip_half_width: float
    youngs_modulus: float
    poisson_ratio: float

    def approach(self, load_per_width, reduced_radius):
        """delta_c(q) and d delta_c / dq (:func:`local_approach`)."""
        return local_approach(
            load_per_width, reduced_radius, self.strip_half_width, self.youngs_modulus, self.poisson_ratio
        )


def hertz_half_width(load_per_width, reduced_radius, contact_modulus):
    """a = sqrt(4 q R* / (pi E*)) (Johnson 1985, eq. 4.43)."""
    return np.sqrt(4.0 * np.asarray(load_per_width) * reduced_radius / (math.pi * contact_modulus))


def contact_modulus(youngs_modulus: float, poisson_ratio: float) -> float:
    """E* of two equal materials: 1/E* = 2 (1 - nu^2) / E."""
    return youngs_modulus / (2.0 * (1.0 - poisson_ratio**2))


def local_approach(load_per_width, reduced_radius, strip_half_width, youngs_modulus, poisson_ratio):
    """delta_c(q) and d delta_c / dq for two bodies of the same material (module docstring).

    Returns arrays shaped like ``load_per_width``; zero load gives zero approach."""
    q = np.maximum(np.asarray(load_per_width, dtype=float), 0.0)
    e_star = contact_modulus(youngs_modulus, poisson_ratio)
    factor = 2.0 / (math.pi * e_star)  # (2/pi) * sum_k (1 - nu^2)/E = 2 / (pi E*)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = hertz_half_width(q, reduced_radius, e_star)
        log_term = np.log(4.0 * strip_half_width / a) - 1.25
        approach = np.where(q > 0, factor * q * log_term, 0.0)
        # d/dq [q (ln(4c) - ln a - 5/4)] with ln a = 0.5 ln q + const: log_term - 1/2
        slope = np.where(q > 0, factor * (log_term - 0.5), np.inf)
    return approach, slope


def max_contact_pressure(load_per_width, reduced_radius, youngs_modulus, poisson_ratio):
    """Hertz line-contact peak pressure p0 = sqrt(q E* / (pi R*)) (Johnson 1985, eq. 4.45)."""
    e_star = contact_modulus(youngs_modulus, poisson_ratio)
    return np.sqrt(np.maximum(load_per_width, 0.0) * e_star / (math.pi * reduced_radius))


# ----------------------------------------------------------------------------- the law per spring
#
# For a contact spring of face width w carrying the force F (q = F / w) the approach above is
#     delta(F) = B F (Lambda - ln(F) / 2),  B = 2 / (pi E* w),
#     Lambda = ln(4 c) - ln(4 R* / (pi E*)) / 2 - 5/4 + ln(w) / 2,
# (F in N), with d delta / dF = B (Lambda - ln(F) / 2 - 1/2). It holds for a << c; where
# ln(4 c / a) - 5/4 falls to 1 (F_cap = exp(2 Lambda - 2), a = 0.42 c) it stops, and above it
# the spring goes on with its tangent there, B / 2, so that the law stays monotone.

LAW_NEWTON_ITERATIONS = 60  #: iterations of the force of a given compression (converges in 3-6)


def law_constants(width, reduced_radius, strip_half_width, youngs_modulus, poisson_ratio):
    """(B, Lambda) of the spring law delta(F) = B F (Lambda - ln(F) / 2) (comment above) for
    springs of face width ``width`` at the reduced radii ``reduced_radius`` (arrays broadcast)."""
    e_star = contact_modulus(youngs_modulus, poisson_ratio)
    width = np.asarray(width, dtype=float)
    compliance = 2.0 / (math.pi * e_star * width)
    log_constant = (
        math.log(4.0 * strip_half_width)
        - 0.5 * np.log(4.0 * np.asarray(reduced_radius, dtype=float) / (math.pi * e_star))
        - 1.25
        + 0.5 * np.log(width)
    )
    return compliance, log_constant


@kernel
def law_compression(force, compliance, log_constant):
    """(delta, d delta / dF) of the spring law at the force ``force`` > 0 (N)."""
    log_cap = 2.0 * log_constant - 2.0
    if math.log(force) > log_cap:
        cap = math.exp(log_cap)
        return compliance * cap + 0.5 * compliance * (force - cap), 0.5 * compliance
    log_term = log_constant - 0.5 * math.log(force)
    return compliance * force * log_term, compliance * (log_term - 0.5)


@kernel
def law_force(compression, compliance, log_constant):
    """F(delta) of the spring law, the inverse of :func:`law_compression` (0 for delta <= 0):
    Newton's method on ln F, ln B + ln F + ln(Lambda - ln(F) / 2) = ln delta, concave and
    increasing in ln F below the cap, from the secant guess ln F = ln(delta / (B Lambda'))."""
    if compression <= 0.0:
        return 0.0
    log_cap = 2.0 * log_constant - 2.0
    cap = math.exp(log_cap)
    if compression >= compliance * cap:
        return cap + (compression - compliance * cap) / (0.5 * compliance)
    target = math.log(compression / compliance)
    x = target - math.log(max(log_constant - 0.5 * target, 1.0))
    for _ in range(LAW_NEWTON_ITERATIONS):
        x = min(x, log_cap)
        log_term = log_constant - 0.5 * x
        step = (x + math.log(log_term) - target) / (1.0 - 0.5 / log_term)
        x -= step
        if abs(step) < 1e-13:
            break
    return math.exp(min(x, log_cap))


@kernel
def law_linearisation(force, compliance, log_constant, gap, floor):
    """(k, e'): the spring law (:func:`law_compression`) linearised at the
    force F, as the linear spring k (-(U.u) - e') = F + k (delta - delta(F)): k = 1 / delta'(F),
    e' = e + delta(F) - F / k. At or below ``floor`` (N): the tangent at the floor through the
    origin (e' = e)."""
    if force <= floor:
        _, slope = law_compression(floor, compliance, log_constant)
        return 1.0 / slope, gap
    delta, slope = law_compression(force, compliance, log_constant)
    return 1.0 / slope, gap + delta - force * slope
