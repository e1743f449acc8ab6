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
