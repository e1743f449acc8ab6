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
