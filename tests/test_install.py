"""A non-editable install carries what the package needs: `nlrom demo` from another folder."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def reuse_compiled_kernels(target: Path) -> int:
    """numba finds a kernel in its on-disk cache (``__pycache__/*.nbi``, ``*.nbc`` beside the
    module) when the module's source has the cached mtime and size: give each installed module
    that is byte for byte the checkout's the checkout's mtime, and copy the checkout's cache
    beside it. The installed copy then loads the kernels this test run compiled instead of
    compiling them again (over a minute on 2 cores); what is not cached yet it compiles. The
    test is of the packaging, not of numba. Returns the cache files copied."""
    package, copied = ROOT / "nlrom", 0
    for source in package.rglob("*.py"):
        installed = target / "nlrom" / source.relative_to(package)
        if installed.is_file() and installed.read_bytes() == source.read_bytes():
            stat = source.stat()
            os.utime(installed, ns=(stat.st_atime_ns, stat.st_mtime_ns))
            for cache in (source.parent / "__pycache__").glob(f"{source.stem}.*.nb[ic]"):
                (installed.parent / "__pycache__").mkdir(exist_ok=True)
                shutil.copy2(cache, installed.parent / "__pycache__" / cache.name)
                copied += 1
    return copied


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
    reuse_compiled_kernels(target)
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
