"""Mesh stiffness sources: Fourier series conventions, GVSB 2015 shape, ISO 6336 method B."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import CASES
from nlrom.case import load_case
from nlrom.errors import NlromInputError
from nlrom.lumped import kernels
from nlrom.stiffness.series import MeshStiffness, from_samples, from_sine_series
from nlrom.stiffness.iso6336 import gvsb_normalised_harmonics, iso6336_mesh_stiffness
from nlrom.lumped.stiffness import mesh_stiffness_from_case


def test_sine_series_is_seed_000_form_and_kernel_agrees():
    """k = k_m + sum k_a_n sin(n phi + phi_n), summed directly, by the object and by the kernel."""
    amplitudes, phases = [1.5e8, 4e7, 1e7], [0.3, -1.2, 2.0]
    k = from_sine_series(1e9, amplitudes, phases)
    phase = np.linspace(0, 40, 301)
    direct = 1e9 + sum(a * np.sin((n + 1) * phase + p) for n, (a, p) in enumerate(zip(amplitudes, phases)))
    np.testing.assert_allclose(k.evaluate(phase), direct, rtol=1e-13)
    row = k.coefficient_row(5)
    np.testing.assert_allclose([kernels.fourier_stiffness(row, p) for p in phase], direct, rtol=1e-12)


def test_samples_give_back_their_harmonics():
    k = MeshStiffness(8e8, (1e8, 0.0, -2e7), (3e7, 5e6, 0.0))
    recovered = from_samples(k.one_cycle(64)[1], harmonics=3)
    np.testing.assert_allclose(recovered.mean, k.mean, rtol=1e-13)
    np.testing.assert_allclose(recovered.cos_coefficients, k.cos_coefficients, atol=1e-5)
    np.testing.assert_allclose(recovered.sin_coefficients, k.sin_coefficients, atol=1e-5)


def test_gvsb_integer_overlap_ratio_gives_constant_stiffness():
    """Helical pairs with an integer overlap ratio have a constant total contact length, so
    the normalised stiffness has no fluctuation (sinc(k eps_beta) = 0); a low overlap ratio
    keeps the spur-like fluctuation between one and two tooth pairs."""
    cos_c, sin_c = gvsb_normalised_harmonics(1.6, 1.0)
    assert np.abs(np.hypot(cos_c, sin_c)).max() < 1e-15
    cos_c, sin_c = gvsb_normalised_harmonics(1.6, 0.0, harmonics=40)
    shape = MeshStiffness(1.0, tuple(cos_c), tuple(sin_c)).one_cycle(2000)[1]
    # single-pair share 2 - eps_alpha = 0.4 of the cycle at the low level
    low = shape < 0.5 * (shape.max() + shape.min())
    assert low.mean() == pytest.approx(0.4, abs=0.02)


def test_iso6336_scales_with_face_width_and_modulus():
    case = load_case(CASES / "helical_backside.toml")
    base = iso6336_mesh_stiffness(case)
    wider = dataclasses.replace(
        case,
        pinion=dataclasses.replace(case.pinion, face_width=0.110, web_thickness=0.110),
        gear=dataclasses.replace(case.gear, face_width=0.100, web_thickness=0.100),
    )
    assert iso6336_mesh_stiffness(wider)["transverse_N_per_m"] == pytest.approx(
        2 * base["transverse_N_per_m"], rel=1e-12
    )
    # standard basic rack, solid blanks: c' in the ISO 6336-1 range 12-14 N/(mm um) for these tooth numbers
    assert 12.0 < base["single_stiffness_N_per_mm_um"] < 14.0
    beta_b = math.radians(9.297485229051809)
    assert base["normal_N_per_m"] * math.cos(beta_b) ** 2 == pytest.approx(base["transverse_N_per_m"], rel=1e-12)


def test_ltca_fit_with_too_few_loads_is_an_input_error(tmp_path):
    text = (
        (CASES / "ev_helical.toml").read_text().replace('stiffness_source = "fourier"', 'stiffness_source = "ltca_fit"')
    )
    text = text.replace("torques_Nm = [80.0, 100.0, 120.0]", "torques_Nm = [80.0, 100.0]", 1)
    (tmp_path / "ltca.toml").write_text(text)
    case = load_case(tmp_path / "ltca.toml")
    with pytest.raises(NlromInputError, match="stiffness_source = 'ltca_fit'"):
        mesh_stiffness_from_case(case)


def test_fourier_source_without_back_side_is_model_b():
    case = load_case(CASES / "friction_helical.toml")
    drive, back = mesh_stiffness_from_case(case)
    assert drive.mean == 3.2e8 and back is drive
