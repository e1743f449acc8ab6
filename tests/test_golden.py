"""Golden test: the numbers of the demo run (meshes, modes, LTCA, ROM, speed-up), of
``nlrom stiffness``, ``nlrom reduce`` and of the lumped studies stay what they were when the
golden file was written (tests/data/golden.json, before the architecture step of issue 15), to a
relative 1e-12. A refactoring that is meant to preserve behaviour must pass it unchanged; a
change of the physics rewrites the file on purpose (``python tests/test_golden.py``) and says so
in its commit. The demo of the test runs from a non-editable install (``pip install .`` into a
folder of its own, started from an empty folder: the demo case is package data), so the one
demo run checks the packaging and the numbers; the file is written from the checkout.

The numbers are bound to the library versions that produced them (gmsh meshes, LAPACK, numba):
on other versions the test still runs, at a relative 1e-7, and says which versions differ. They
are also bound to one BLAS thread (tests/conftest.py sets it, also when this file writes them):
the ROM's basis within degenerate eigenpairs follows the round-off of the thread count.
"""

import contextlib
import io
import json
import math
import os
import platform
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden.json"
CASES = ROOT / "cases"
RTOL = 1e-12
RTOL_OTHER_VERSIONS = 1e-7
# Keys that are wall-clock times or file locations, not results.
NOT_RESULTS = {"build_s", "setup_s", "solve_s", "wall_s", "cached", "file", "files", "png"}
# Relative frequency errors and 1 - MAC of an exact reduction are round-off of the frequencies
# (compared themselves to 1e-12): they are held to an absolute 1e-9 (% and MAC).
ROUND_OFF_KEYS = {"max_freq_error_pct", "min_mac"}
ROUND_OFF_ATOL = 1e-9
RUN_DECIMATION = 499  # every 499th sample of the run's time series is kept


def library_versions() -> dict:
    import gmsh
    import numba
    import numpy
    import scipy

    return {
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "gmsh": gmsh.__version__,
    }


def _cli_json(*argv) -> dict | list:
    from nlrom.cli import main

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        assert main([str(a) for a in argv]) == 0
    return json.loads(buffer.getvalue())


def _array_figures(values) -> dict:
    """Sum, sum of squares and the largest magnitude of an array: a change of any entry beyond
    round-off moves at least one of them."""
    import numpy as np

    a = np.asarray(values, dtype=float).ravel()
    return {
        "sum": float(a.sum()),
        "sum_sq": float(np.dot(a, a)),
        "max_abs": float(np.abs(a).max(initial=0.0)),
        "size": int(a.size),
    }


def _hdf5_figures(path: Path) -> dict:
    import h5py
    import numpy as np

    figures = {}
    with h5py.File(path, "r") as f:

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and obj.dtype.kind in "fiu" and obj.size:
                figures[name] = _array_figures(obj[()])

        f.visititems(visit)
        figures["attrs"] = {
            k: (v.tolist() if isinstance(v, (np.ndarray, np.generic)) else v)
            for k, v in f.attrs.items()
            if not isinstance(v, (str, bytes)) and k not in NOT_RESULTS
        }
    return figures


def reuse_compiled_kernels(target: Path) -> None:
    """numba finds a kernel in its on-disk cache (``__pycache__/*.nbi``, ``*.nbc`` beside the
    module) when the module's source has the cached mtime and size: each installed module that
    is byte for byte the checkout's gets the checkout's mtime and a copy of its cache. The
    installed copy then loads the kernels this test run compiled instead of compiling them again
    (over a minute on 2 cores); what is not cached yet it compiles. The test is of the
    packaging, not of numba."""
    package = ROOT / "nlrom"
    for source in package.rglob("*.py"):
        installed = target / "nlrom" / source.relative_to(package)
        if installed.is_file() and installed.read_bytes() == source.read_bytes():
            stat = source.stat()
            os.utime(installed, ns=(stat.st_atime_ns, stat.st_mtime_ns))
            for cache in (source.parent / "__pycache__").glob(f"{source.stem}.*.nb[ic]"):
                (installed.parent / "__pycache__").mkdir(exist_ok=True)
                shutil.copy2(cache, installed.parent / "__pycache__" / cache.name)


def installed_demo(site: Path):
    """``pip install .`` (non-editable, into ``site``; the dependencies are this environment's)
    and a runner of ``nlrom demo --output out`` from that copy in a folder ``work`` (the meshes
    in its default ``meshes/``), which returns the demo's printout."""
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site), str(ROOT)],
        check=True,
        capture_output=True,
    )
    assert (site / "nlrom" / "data" / "demo.toml").is_file()
    reuse_compiled_kernels(site)
    env = os.environ | {"PYTHONPATH": str(site), "MPLBACKEND": "Agg"}

    def run(work: Path) -> str:
        work.mkdir(parents=True, exist_ok=True)
        where = subprocess.run(
            [sys.executable, "-c", "import nlrom; print(nlrom.__file__)"],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        assert where.stdout.strip().startswith(str(site))  # the installed copy, not the checkout
        demo = subprocess.run(
            [sys.executable, "-m", "nlrom.cli", "demo", "--output", "out"],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
        )
        assert demo.returncode == 0, demo.stderr[-2000:]
        return demo.stdout

    return run


def collect(work: Path, run_demo=None) -> tuple[dict, str]:
    """Run the demo (``run_demo(work)``, e.g. :func:`installed_demo`'s, which returns the
    printout; default: in this process) into ``work/meshes`` and ``work/out``, then the verbs;
    their numbers and the demo's printout."""
    import h5py
    from nlrom.case import load_case
    from nlrom.cli import main
    from nlrom.contact.ltca import contact_setup, mesh_stiffness_study
    from nlrom.mesh import body_meshes

    meshes, out = work / "meshes", work / "out"
    if run_demo is None:
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            assert main(["demo", "--mesh-dir", str(meshes), "--output", str(out)]) == 0
        printout = buffer.getvalue()
    else:
        printout = run_demo(work)
    demo = load_case(CASES / "demo.toml")
    run = out / "run_20Nm.h5"
    with h5py.File(run, "r") as f:
        series = {k: f[k][::RUN_DECIMATION].astype(float).tolist() for k in ("dte_m", "ste_m", "speed_rpm")}
    study = mesh_stiffness_study(
        demo, setup=contact_setup(demo, {k: r.body for k, r in body_meshes(demo, 2, meshes).items()})
    )
    lumped = CASES / "helical_backside.toml"
    return {
        "versions": library_versions(),
        "demo_run": _hdf5_figures(run) | {"series": series},
        "demo_rom_file": _hdf5_figures(meshes / "demo" / "rom_16.h5"),
        "reduce": _cli_json("reduce", CASES / "demo.toml", "--mesh-dir", meshes, "--json"),
        "stiffness": study.summary(),
        "lumped_runup": _cli_json("lumped", lumped, "--study", "runup", "--json"),
        "lumped_stiffness": _cli_json("lumped", lumped, "--study", "stiffness", "--json"),
        "lumped_backlash": _cli_json("lumped", lumped, "--study", "backlash", "--half-backlash-um", 8, "--json"),
    }, printout


def flatten(tree, prefix: str = "") -> dict:
    """Numbers (and booleans, strings that are not paths) of a JSON tree by their path."""
    flat = {}
    if isinstance(tree, dict):
        for k, v in tree.items():
            if k not in NOT_RESULTS:
                flat |= flatten(v, f"{prefix}/{k}")
    elif isinstance(tree, (list, tuple)):
        for i, v in enumerate(tree):
            flat |= flatten(v, f"{prefix}[{i}]")
    else:
        flat[prefix] = tree
    return flat


def mismatches(golden: dict, now: dict, rtol: float) -> list[str]:
    """Every golden number that is missing now or differs beyond ``rtol`` (new keys are free)."""
    found = flatten(now)
    bad = []
    for key, want in flatten(golden).items():
        if key.startswith("/versions"):
            continue
        if key not in found:
            bad.append(f"{key}: missing (golden {want!r})")
            continue
        got = found[key]
        if isinstance(want, bool) or not isinstance(want, (int, float)) or want is None:
            if got != want:
                bad.append(f"{key}: {got!r} != golden {want!r}")
            continue
        if isinstance(got, bool) or not isinstance(got, (int, float)):
            bad.append(f"{key}: {got!r} is not a number (golden {want!r})")
            continue
        atol = ROUND_OFF_ATOL if key.rsplit("/", 1)[-1] in ROUND_OFF_KEYS else 0.0
        if math.isnan(want) and math.isnan(got):
            continue
        if not abs(got - want) <= atol + rtol * abs(want):
            bad.append(f"{key}: {got!r} != golden {want!r} (rel {abs(got - want) / max(abs(want), 1e-300):.1e})")
    return bad


@pytest.mark.skipif(not GOLDEN.exists(), reason="no golden file: write it with python tests/test_golden.py")
def test_demo_from_a_non_editable_install_end_to_end_and_golden_numbers_unchanged(tmp_path):
    golden = json.loads(GOLDEN.read_text())
    work = tmp_path / "elsewhere"
    now, printout = collect(work, installed_demo(tmp_path / "site"))
    assert "eps_alpha" in printout and "coupled DoFs" in printout and "ISO 6336" in printout
    assert "demo done" in printout
    out = work / "out"
    assert len(list((out / "modes").glob("*.png"))) == 12
    assert len(list((out / "stiffness").glob("*.png"))) == 3
    assert any((out / "dynamics").glob("*.png"))
    assert (work / "meshes" / "demo" / "gear_2d.msh").stat().st_size > 0
    differ = {k: (v, now["versions"].get(k)) for k, v in golden["versions"].items() if now["versions"].get(k) != v}
    rtol = RTOL_OTHER_VERSIONS if differ else RTOL
    bad = mismatches(golden, now, rtol)
    assert not bad, (
        f"{len(bad)} of {len(flatten(golden))} golden numbers moved beyond rtol {rtol:g}"
        + (f" (library versions differ from the golden file's: {differ})" if differ else "")
        + ":\n"
        + "\n".join(bad[:40])
    )
    assert len(flatten(golden)) > 1000  # the file holds the whole chain, not a handful of figures


if __name__ == "__main__":  # write the golden file (on purpose only: see the module docstring)
    import tempfile

    import conftest  # noqa: F401  (one BLAS thread, as in the test run: set before numpy loads)

    with tempfile.TemporaryDirectory() as work:
        figures, _ = collect(Path(work))
    GOLDEN.parent.mkdir(parents=True, exist_ok=True)
    GOLDEN.write_text(json.dumps(figures, indent=1, sort_keys=True) + "\n")
    print(f"{GOLDEN}: {len(flatten(figures))} numbers", file=sys.stderr)
