"""Linear isotropic elastic material and its elasticity matrices (Voigt notation)."""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class IsotropicMaterial:
    """Linear isotropic elastic material, SI units.

    Any object with the attributes ``youngs_modulus`` [Pa], ``poisson_ratio`` [-] and
    ``density`` [kg/m3] is accepted where a material is expected; this class is one.
    """

    youngs_modulus: float
    poisson_ratio: float
    density: float

    def __post_init__(self):
        validate_material(self)

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)) [Pa]."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


def validate_material(material) -> None:
    """Raise ValueError naming the property when a material is not physical.

    Allowed ranges: youngs_modulus > 0, -1 < poisson_ratio < 0.5, density > 0.
    """
    for name in ("youngs_modulus", "poisson_ratio", "density"):
        if not hasattr(material, name):
            raise ValueError(f"material has no attribute '{name}'")
        if not np.isfinite(getattr(material, name)):
            raise ValueError(f"material {name} must be finite, got {getattr(material, name)}")
    if material.youngs_modulus <= 0.0:
        raise ValueError(f"youngs_modulus must be > 0 Pa, got {material.youngs_modulus}")
    if not -1.0 < material.poisson_ratio < 0.5:
        raise ValueError(f"poisson_ratio must lie in (-1, 0.5), got {material.poisson_ratio}")
    if material.density <= 0.0:
        raise ValueError(f"density must be > 0 kg/m3, got {material.density}")


def plane_stress_elasticity(youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """Plane-stress elasticity matrix D, sigma = D eps, eps = (exx, eyy, gamma_xy).

    D = E / (1 - nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]]
    (Zienkiewicz & Taylor, The Finite Element Method, vol. 1, eq. 6.8).
    """
    nu = poisson_ratio
    return youngs_modulus / (1.0 - nu**2) * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, (1.0 - nu) / 2.0]])


def plane_strain_elasticity(youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """Plane-strain elasticity matrix (eps_zz = 0): the plane-stress matrix of
    E' = E / (1 - nu^2), nu' = nu / (1 - nu) (Zienkiewicz & Taylor, vol. 1, eq. 6.10)."""
    nu = poisson_ratio
    return plane_stress_elasticity(youngs_modulus / (1.0 - nu**2), nu / (1.0 - nu))


def generalised_plane_elasticity(youngs_modulus: float, poisson_ratio: float, strain_fraction: float) -> np.ndarray:
    """D = (1 - psi) D_plane_stress + psi D_plane_strain, psi in [0, 1]: a face of which the
    fraction psi is held in plane strain and the rest is free (see :mod:`nlrom.fe.plane_model`).
    The shear term is G in both, so in-plane shear (body torsion) does not depend on psi."""
    if not 0.0 <= strain_fraction <= 1.0:
        raise ValueError(f"plane-strain fraction must lie in [0, 1], got {strain_fraction}")
    return (1.0 - strain_fraction) * plane_stress_elasticity(
        youngs_modulus, poisson_ratio
    ) + strain_fraction * plane_strain_elasticity(youngs_modulus, poisson_ratio)


def solid_elasticity(youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """3D isotropic elasticity matrix D, eps = (exx, eyy, ezz, gamma_yz, gamma_xz, gamma_xy).

    D = lambda 1 1^T + mu diag(2, 2, 2, 1, 1, 1), lambda = E nu / ((1 + nu)(1 - 2 nu)),
    mu = E / (2 (1 + nu)) (Zienkiewicz & Taylor, vol. 1, eq. 6.27).
    """
    nu = poisson_ratio
    lame_lambda = youngs_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    lame_mu = youngs_modulus / (2.0 * (1.0 + nu))
    elasticity = np.zeros((6, 6))
    elasticity[:3, :3] = lame_lambda
    elasticity += np.diag([2.0 * lame_mu] * 3 + [lame_mu] * 3)
    return elasticity


def elasticity_matrix(material, dimension: int) -> np.ndarray:
    """Plane-stress D for ``dimension`` 2, 3D D for ``dimension`` 3."""
    validate_material(material)
    if dimension == 2:
        return plane_stress_elasticity(material.youngs_modulus, material.poisson_ratio)
    if dimension == 3:
        return solid_elasticity(material.youngs_modulus, material.poisson_ratio)
    raise ValueError(f"dimension must be 2 or 3, got {dimension}")
