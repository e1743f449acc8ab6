"""docs/examples/*.py, the Python API's short scripts, run as a user runs them; each result is
checked against what the physics says it must be."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def _example(name):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_is_run_here():
    assert {p.stem for p in EXAMPLES.glob("*.py")} == {"nlrom_speed_up", "lumped_run_up", "sweep"}


def test_nlrom_speed_up_example(tmp_path):
    """The ROM's stiffness table is the LTCA's (its STE at the same 8 positions, to round-off);
    the short speed-up keeps every pair in contact and its mean DTE is the static one."""
    out = _example("nlrom_speed_up").main(tmp_path)
    rom, result = out["rom"], out["report"]
    assert rom.ste[0, :, 0].mean() * 1e6 == pytest.approx(out["ste_mean_um"], rel=1e-9)
    assert result.contact_loss_steps == 0 and result.impacts == 0
    assert abs(result.mean_offset_um).max() < 0.05 * out["ste_mean_um"]


def test_lumped_run_up_example():
    """[Backside-6DOF]'s run-up: the mesh mode lies above 10000 rpm, so the peak is its second-order
    super-harmonic resonance at half its speed (3 %)."""
    out = _example("lumped_run_up").main()
    mesh_mode_rpm = max(out["model"].natural_frequencies()) * 60 / out["model"].pinion_teeth
    assert out["summary"]["peak_speed_rpm"] == pytest.approx(mesh_mode_rpm / 2, rel=0.03)


def test_sweep_example(tmp_path):
    """Two torques on Dask: the linear resonance sits at the same speed, the response grows with
    the load, and the catalogue is written."""
    outcome = _example("sweep").main(tmp_path)
    rows = sorted(outcome.rows, key=lambda r: r["torque_Nm"])
    assert [r["status"] for r in rows] == ["done", "done"]
    assert rows[0]["peak_speed_rpm"] == rows[1]["peak_speed_rpm"]
    assert rows[1]["peak_amplitude_um"] > 2 * rows[0]["peak_amplitude_um"]
    assert all(p.exists() for p in outcome.catalogue)
