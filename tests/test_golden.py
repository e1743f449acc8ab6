"""Golden test: the numbers of the demo run (meshes, modes, LTCA, ROM, speed-up), of
``nlrom stiffness``, ``nlrom reduce`` and of the lumped studies stay what they were when the
golden file was written (tests/data/golden.json). A refactoring that is meant to preserve
behaviour must pass it unchanged; a change of the physics rewrites the file on purpose
(``python tests/test_golden.py``) and says so in its commit. The demo of the test runs from a
non-editable install (``pip install .`` into a folder of its own, started from an empty folder:
the demo case is package data), so the one demo run checks the packaging and the numbers; the
file is written from the checkout.

The numbers hold on any machine, which is what they are compared for:

* basis-invariant figures (frequencies, coupled modes, STE, stiffness tables,
  lumped results, every integer and choice, the auxiliary nodes among them) to a relative
  :data:`RTOL` = 1e-10;
* canonical ROM numbers (:data:`CANONICAL_DATASETS`: the reduced matrices, transfers and rigid
  coordinates, which depend on the basis chosen within degenerate eigenspaces; the modes are
  rotated to a canonical basis, :mod:`nlrom.fe.modal`) to a relative :data:`CANONICAL_RTOL` =
  1e-8, a sum to that fraction of sqrt(size) times the array's norm;
* round-off (the frequency errors and 1 - MAC of the exact reduction, :data:`ROUND_OFF_KEYS`)
  to an absolute 1e-9 (% and MAC);
* what the stepper integrates over the demo's 330,000 steps (DTE, contact forces, the
  checkpoint state) to a relative :data:`RUN_RTOL` = 1e-9: under another OpenBLAS kernel the
  demo's DTE samples moved by up to 4.3e-10 (about 3e-15 m) while all before the stepper held
  1e-10, and a short run on one and the same ROM file by 2.6e-10: the stepper's own arithmetic
  (its per-position modal operators come from LAPACK, whose round-off follows the kernel); float32
  datasets (contact forces) to two units in their last place;
* of the run's checkpoint state, which is in the stepper's modal basis (per position, fixed by
  LAPACK only up to rotations within degenerate clusters), the sums of squares (its norm) only.

A refactoring is checked on the machine and libraries that wrote the golden file with
``NLROM_GOLDEN_RTOL=1e-12 pytest tests/test_golden.py``: every number then to that relative
tolerance (:data:`STRICT_RTOL`), the float32 datasets and the round-off figures included.

The figures are the same under other OpenBLAS kernels, BLAS thread counts and numba targets:
tests/test_golden_variants.py builds the ROM and runs a short speed-up in subprocesses with each
(:data:`VARIANTS`). On other library versions the test still runs, at a relative 1e-7, and says
which versions differ.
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
RTOL = 1e-10
CANONICAL_RTOL = 1e-8
RTOL_OTHER_VERSIONS = 1e-7
STRICT_RTOL = float(os.environ.get("NLROM_GOLDEN_RTOL", 0.0)) or None  #: set: one tolerance for every number
# Keys that are wall-clock times or file locations, not results.
NOT_RESULTS = {"build_s", "setup_s", "solve_s", "wall_s", "cached", "file", "files", "png"}
# Relative frequency errors and 1 - MAC of an exact reduction are round-off of the frequencies
# (compared themselves to 1e-10): they are held to an absolute 1e-9 (% and MAC).
ROUND_OFF_KEYS = {"max_freq_error_pct", "min_mac", "frequency_error_pct", "mac"}
ROUND_OFF_ATOL = 1e-9
#: the ROM datasets whose numbers follow the (canonical) basis within degenerate eigenspaces
CANONICAL_DATASETS = {"stiffness", "mass", "transfer", "transfer_displacement", "rigid_coordinates"}
#: the checkpoint's state vectors, in the stepper's modal basis: only their sums of squares hold
MODAL_STATE = ("/checkpoint/u", "/checkpoint/v", "/checkpoint/a")
#: the speed-ups (the demo's, and the short run of tests/test_golden_variants.py) and the series
#: their stepper integrates: held to RUN_RTOL, float32 datasets to two of their units in the last place
RUNS = {"demo_run", "short_run"}
STEPPER_SERIES = ("dte_m", "contact_force_N", "checkpoint/u", "checkpoint/v", "checkpoint/a")
RUN_RTOL = 1e-9
FLOAT32_DATASETS = {"contact_force_N"}
FLOAT32_RTOL = 2.0**-23
#: the environments the golden figures must not depend on (tests/test_golden_variants.py): OpenBLAS
#: kernels this x86-64 CPU executes besides its own (Haswell on AVX2 machines), two BLAS threads
#: instead of one, and numba compiling for a generic x86-64 CPU instead of the host
VARIANTS = {
    "OpenBLAS Sandybridge kernel": {"OPENBLAS_CORETYPE": "SandyBridge"},
    "OpenBLAS Nehalem kernel": {"OPENBLAS_CORETYPE": "Nehalem"},
    "two BLAS threads": {"OMP_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2", "MKL_NUM_THREADS": "2"},
    "numba for a generic CPU": {"NUMBA_CPU_NAME": "generic"},
}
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
    from nlrom.contact.ltca import contact_setup
    from nlrom.contact.study import mesh_stiffness_study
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


def _tolerance(key: str, flat: dict, rtol: float) -> tuple[float, float] | None:
    """(absolute, relative) tolerance of one flattened golden key (module docstring), None for
    a figure that is not compared (a modal state's sum and largest entry)."""
    parts = key.rsplit("/", 2)
    dataset, figure = (parts[-2], parts[-1]) if len(parts) == 3 else ("", parts[-1])
    if STRICT_RTOL is not None:
        return 0.0, STRICT_RTOL
    if figure in ROUND_OFF_KEYS or dataset in ROUND_OFF_KEYS:
        return ROUND_OFF_ATOL, rtol
    if key.rsplit("/", 1)[0].endswith(MODAL_STATE) and figure not in ("sum_sq", "size"):
        return None
    if key.split("/")[1] in RUNS and any(f"/{name}" in key for name in STEPPER_SERIES):
        return 0.0, max(rtol, FLOAT32_RTOL if dataset in FLOAT32_DATASETS else RUN_RTOL)
    if key.startswith("/demo_rom_file/") and dataset in CANONICAL_DATASETS:
        relative = max(rtol, CANONICAL_RTOL)
        if figure == "sum":  # a sum of entries known to `relative` of the array's scale
            stem = key.rsplit("/", 1)[0]
            return relative * math.sqrt(flat[f"{stem}/size"] * flat[f"{stem}/sum_sq"]), 0.0
        return 0.0, relative
    return 0.0, rtol


def mismatches(golden: dict, now: dict, rtol: float = RTOL) -> list[str]:
    """Every golden number that is missing now or differs beyond its tolerance
    (:func:`_tolerance`; new keys are free)."""
    found = flatten(now)
    flat_golden = flatten(golden)
    bad = []
    for key, want in flat_golden.items():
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
        tolerance = _tolerance(key, flat_golden, rtol)
        if tolerance is None or (math.isnan(want) and math.isnan(got)):
            continue
        atol, relative = tolerance
        if not abs(got - want) <= atol + relative * abs(want):
            bad.append(f"{key}: {got!r} != golden {want!r} (rel {abs(got - want) / max(abs(want), 1e-300):.1e})")
    return bad


def variant_figures(work: Path, meshes: Path) -> dict:
    """What tests/test_golden_variants.py compares across environments, computed in ``work``
    from the demo meshes in ``meshes`` (copied; gmsh does not use BLAS): the demo ROM built at
    16 positions (``nlrom reduce --json`` and the ROM file's figures, the same as the golden
    file's) and a short speed-up on it (1000 to 1300 rpm in 0.05 s at 20 N m: the stepper's
    numba code on the ROM's numbers)."""
    import h5py
    from nlrom.case import load_case
    from nlrom.dynamics.run import Manoeuvre, simulate
    from nlrom.reduction.rom import load_rom, rom_path

    shutil.copytree(meshes, work / "meshes")
    case = load_case(CASES / "demo.toml")
    reduce = _cli_json("reduce", CASES / "demo.toml", "--mesh-dir", work / "meshes", "--json")
    rom_file = rom_path(case, 16, work / "meshes")
    run = simulate(
        case,
        load_rom(rom_file),
        20.0,
        work / "run.h5",
        Manoeuvre(1000 * math.pi / 30, 1300 * math.pi / 30, 0.05),
        progress=False,
    )
    with h5py.File(rom_file, "r") as f:
        built_with = json.loads(f.attrs["built_with"])
    return {
        "reduce": reduce,
        "demo_rom_file": _hdf5_figures(rom_file),
        "short_run": _hdf5_figures(run),
        "built_with": built_with,
    }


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

    if sys.argv[1:2] == ["--variant"]:  # tests/test_golden_variants.py: python test_golden.py --variant MESHES OUT
        meshes, out = Path(sys.argv[2]), Path(sys.argv[3])
        with tempfile.TemporaryDirectory() as work:
            out.write_text(json.dumps(variant_figures(Path(work), meshes)))
        sys.exit(0)
    with tempfile.TemporaryDirectory() as work:
        figures, _ = collect(Path(work))
    GOLDEN.parent.mkdir(parents=True, exist_ok=True)
    GOLDEN.write_text(json.dumps(figures, indent=1, sort_keys=True) + "\n")
    print(f"{GOLDEN}: {len(flatten(figures))} numbers", file=sys.stderr)
