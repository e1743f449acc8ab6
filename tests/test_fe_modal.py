"""Modal analysis: normalisation, MAC, rigid-body mass properties from M, progress."""
import numpy as np
import pytest

from nlrom.fe.assembly import assemble_stiffness_and_mass
from nlrom.fe.material import IsotropicMaterial
from nlrom.fe.modal import (modal_analysis, modal_assurance_criterion,
                            polar_moment_of_inertia, total_mass)
from nlrom.fe.structured_mesh import annulus_mesh

STEEL = IsotropicMaterial(youngs_modulus=210e9, poisson_ratio=0.3, density=7850.0)
INNER_RADIUS, OUTER_RADIUS, FACE_WIDTH = 0.03, 0.08, 0.012


@pytest.fixture(scope="module")
def annulus():
    nodes, elements = annulus_mesh(INNER_RADIUS, OUTER_RADIUS, 4, 40)
    stiffness, mass = assemble_stiffness_and_mass(nodes, elements, "tri6", STEEL, FACE_WIDTH)
    return nodes, elements, stiffness, mass


@pytest.fixture(scope="module")
def free_modes(annulus):
    _, _, stiffness, mass = annulus
    return modal_analysis(stiffness, mass, mode_count=9)


def test_annulus_mass_and_polar_inertia_from_mass_matrix(annulus):
    """m = rho t pi (Ro^2 - Ri^2), J_z = rho t pi (Ro^4 - Ri^4) / 2, to 0.1% (curved
    quadratic edges; with 40 cells round the measured errors are ~1e-6 and ~3e-6)."""
    nodes, _, _, mass = annulus
    rho_t = STEEL.density * FACE_WIDTH
    assert total_mass(mass, nodes) == pytest.approx(
        rho_t * np.pi * (OUTER_RADIUS**2 - INNER_RADIUS**2), rel=1e-3)
    assert polar_moment_of_inertia(mass, nodes, np.zeros(2)) == pytest.approx(
        rho_t * np.pi * (OUTER_RADIUS**4 - INNER_RADIUS**4) / 2, rel=1e-3)
    # parallel-axis theorem: J about c = J about the centroid + m |c|^2
    offset = np.array([0.01, -0.02])
    assert polar_moment_of_inertia(mass, nodes, offset) == pytest.approx(
        polar_moment_of_inertia(mass, nodes, np.zeros(2))
        + total_mass(mass, nodes) * offset @ offset, rel=1e-12)


def test_modes_are_mass_normalised_and_stiffness_orthogonal(annulus, free_modes):
    """phi^T M phi = I, phi^T K phi = diag(omega^2); free body: 3 rigid modes first."""
    _, _, stiffness, mass = annulus
    shapes = free_modes.mode_shapes
    np.testing.assert_allclose(shapes.T @ (mass @ shapes), np.eye(9), atol=1e-10)
    modal_stiffness = shapes.T @ (stiffness @ shapes)
    scale = free_modes.eigenvalues[-1]
    np.testing.assert_allclose(modal_stiffness, np.diag(free_modes.eigenvalues),
                               atol=1e-9 * scale)
    assert np.all(np.diff(free_modes.eigenvalues) >= 0)
    assert np.all(free_modes.frequencies_hz[:3] < 1e-6 * free_modes.frequencies_hz[3])
    np.testing.assert_allclose(free_modes.frequencies_hz,
                               np.sqrt(np.clip(free_modes.eigenvalues, 0, None)) / (2 * np.pi))


def test_nodal_mode_shapes_are_the_mesh_dofs(annulus, free_modes):
    nodes = annulus[0]
    nodal = free_modes.nodal_mode_shapes(2)
    assert nodal.shape == (9, len(nodes), 2)
    np.testing.assert_array_equal(nodal[5, :, 1], free_modes.mode_shapes[1::2, 5])


def test_mac_is_identity_for_mass_orthogonal_modes_and_scale_invariant(annulus, free_modes):
    mass = annulus[3]
    shapes = free_modes.mode_shapes[:, 3:]
    np.testing.assert_allclose(modal_assurance_criterion(shapes, shapes, mass), np.eye(6),
                               atol=1e-12)
    plain = modal_assurance_criterion(shapes, -3.0 * shapes)
    np.testing.assert_allclose(np.diag(plain), 1.0, rtol=1e-14)
    assert np.all((plain >= 0.0) & (plain <= 1.0 + 1e-14))


def test_progress_goes_to_the_callback_and_nothing_is_printed(annulus, capsys):
    _, _, stiffness, mass = annulus
    messages = []
    modal_analysis(stiffness, mass, mode_count=4, progress=messages.append)
    assert messages[0].startswith("factorised") and messages[-1].startswith("4 modes")
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_positive_shift_finds_the_same_elastic_modes(annulus, free_modes):
    """The result does not depend on the shift: a shift between the modes sought gives the
    same elastic frequencies (no rigid mode near it)."""
    _, _, stiffness, mass = annulus
    shifted = modal_analysis(stiffness, mass, mode_count=2,
                             shift=0.9 * free_modes.eigenvalues[3])
    np.testing.assert_allclose(shifted.frequencies_hz, free_modes.frequencies_hz[3:5],
                               rtol=1e-10)


def test_mode_count_is_checked(annulus):
    _, _, stiffness, mass = annulus
    with pytest.raises(ValueError, match="mode_count"):
        modal_analysis(stiffness, mass, mode_count=0)
