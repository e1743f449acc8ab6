import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CASES = ROOT / "cases"
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def hcr_case():
    from nlrom.case import load_case
    return load_case(CASES / "hcr_spur.toml")


@pytest.fixture(scope="session")
def hcr_pair(hcr_case):
    from nlrom.geometry import pair_geometry
    return pair_geometry(hcr_case)


def make_unstable(monkeypatch, run_module, damping: float = -20000.0):
    """Patch ``run_module.stepper_operators`` to give every dynamic mode negative damping: the
    state of any run then blows up (a diverging run on demand)."""
    import dataclasses

    real = run_module.stepper_operators

    def unstable(*args, **kwargs):
        ops = real(*args, **kwargs)
        return dataclasses.replace(ops, modal_damping=damping * ops.dynamic_modes)
    monkeypatch.setattr(run_module, "stepper_operators", unstable)


def killed_run(monkeypatch, run_module, run, kill_at: int):
    """Call ``run()`` with ``run_module._append`` raising KeyboardInterrupt after its
    ``kill_at``-th call (the run dies there, before its next checkpoint); the patch is undone."""
    import pytest

    real = run_module._append
    calls = {"n": 0}

    def dying_append(f, data):
        real(f, data)
        calls["n"] += 1
        if calls["n"] == kill_at:
            raise KeyboardInterrupt
    monkeypatch.setattr(run_module, "_append", dying_append)
    with pytest.raises(KeyboardInterrupt):
        run()
    monkeypatch.setattr(run_module, "_append", real)
