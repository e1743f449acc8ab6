"""A non-editable install carries what the package needs: `nlrom demo` from another folder."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_non_editable_install_runs_the_demo_from_another_folder(tmp_path):
    """`pip install .` (non-editable, into its own target folder; the dependencies are those of
    this environment), then `nlrom demo` from an empty folder: the demo case is package data."""
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(ROOT)],
        check=True,
        capture_output=True,
    )
    assert (target / "nlrom" / "data" / "demo.toml").is_file()
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = os.environ | {"PYTHONPATH": str(target), "MPLBACKEND": "Agg"}
    check = subprocess.run(
        [sys.executable, "-c", "import nlrom, sys; print(nlrom.__file__)"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert check.stdout.strip().startswith(str(target))  # the installed copy, not the checkout
    demo = subprocess.run(
        [sys.executable, "-m", "nlrom.cli", "demo", "--output", "out"],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
    )
    assert demo.returncode == 0, demo.stderr[-2000:]
    assert (work / "out" / "dynamics").is_dir() and any((work / "out" / "modes").glob("*.png"))
