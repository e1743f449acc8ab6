"""Benchmark: sparse direct solvers on 3D gear bodies (the choice of issue 16, item 4).

The hcr_spur gear is meshed in 3D (tet10) at two or three sizes; its stiffness and mass are
assembled once and stored. Each candidate then runs in its own process (so that its peak
memory, ru_maxrss, is its own) on A = K - sigma M (sigma = nlrom.fe.modal.default_shift < 0,
so A is symmetric positive definite for the free body, as in the shift-invert of the modes):

- factorisation time,
- 100 right-hand sides solved (one block where the solver takes one, else one by one) and the
  largest relative residual |A x - b| / |b|,
- the 20 lowest modes by shift-invert Lanczos (scipy eigsh with the solver as OPinv), their
  time and the largest frequency difference to SuperLU's.

Candidates: SuperLU (scipy, the fallback), MKL Pardiso (pypardiso) as nlrom.fe.solver calls it
(real unsymmetric LU) and for a symmetric positive definite matrix (``pardiso-spd``: Cholesky of
the upper triangle; ``pardiso-lean``: the same with phase-33 solves that skip pypardiso's
per-call checks of A), CHOLMOD through cholespy
and QDLDL (qdldl), each where it is installed (``pip install cholespy qdldl`` to measure them;
they are not dependencies). Run:  python tools/bench_solver.py [--sizes coarse,medium]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: mesh sizes (m) of the 3D gear; "coarse" gives 295,218 DoFs (the seed's two bodies: 536,004)
SIZES = {
    "coarse": {"flank_element_size_mm": 3.0, "body_element_size_mm": 9.0, "axial_element_size_mm": 7.0},
    "medium": {"flank_element_size_mm": 2.0, "body_element_size_mm": 6.0, "axial_element_size_mm": 5.0},
}
CANDIDATES = ("superlu", "pardiso", "pardiso-spd", "pardiso-lean", "cholmod", "qdldl")
RIGHT_HAND_SIDES = 100
MODES = 20


def assemble(size: str, folder: Path) -> Path:
    """K and M of the hcr_spur gear in 3D at ``size``, stored as one npz."""
    import scipy.sparse as sp

    from nlrom.case import load_case
    from nlrom.fe.body_model import body_model
    from nlrom.geometry import pair_geometry
    from nlrom.mesh import build_body_mesh

    case = load_case(ROOT / "cases" / "hcr_spur.toml")
    case = case.with_values({f"mesh.{key}": value for key, value in SIZES[size].items()})
    model = body_model(case, "gear", mesh=build_body_mesh(case, pair_geometry(case), "gear", 3))
    path = folder / f"gear_3d_{size}.npz"
    stiffness, mass = sp.csr_matrix(model.stiffness), sp.csr_matrix(model.mass)
    np.savez(
        path,
        k_data=stiffness.data,
        k_indices=stiffness.indices,
        k_indptr=stiffness.indptr,
        m_data=mass.data,
        m_indices=mass.indices,
        m_indptr=mass.indptr,
    )
    return path


def load(path: Path):
    import scipy.sparse as sp

    z = np.load(path)
    n = len(z["k_indptr"]) - 1
    return (
        sp.csr_matrix((z["k_data"], z["k_indices"], z["k_indptr"]), shape=(n, n)),
        sp.csr_matrix((z["m_data"], z["m_indices"], z["m_indptr"]), shape=(n, n)),
    )


def factorise(candidate: str, matrix):
    """A solve(b) for b of shape (n,) or (n, m), from one factorisation of ``matrix``."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    if candidate == "superlu":
        lu = spla.splu(sp.csc_matrix(matrix))
        return lu.solve
    if candidate.startswith("pardiso"):
        import pypardiso

        solver = pypardiso.PyPardisoSolver()
        if candidate != "pardiso":  # real symmetric positive definite: Cholesky of the upper triangle
            solver.set_matrix_type(2)
            matrix = sp.triu(matrix, format="csr")
        matrix = sp.csr_matrix(matrix)
        matrix.sort_indices()
        solver.factorize(matrix)
        if candidate != "pardiso-lean":
            return lambda b: solver.solve(matrix, np.asarray(b, dtype=float))

        def lean(b):  # phase 33 only: pypardiso's solve() re-checks and re-hashes A, O(nnz), at every call
            solver.set_phase(33)
            return solver._call_pardiso(matrix, np.asfortranarray(b, dtype=float))

        return lean
    if candidate == "cholmod":
        import cholespy

        csc = sp.csc_matrix(matrix)
        csc.sort_indices()
        factor = cholespy.CholeskySolverD(
            csc.shape[0], csc.indptr.astype(np.int32), csc.indices.astype(np.int32), csc.data, cholespy.MatrixType.CSC
        )

        def solve(b):
            b = np.ascontiguousarray(b, dtype=float)
            x = np.empty_like(b)
            factor.solve(b, x)
            return x

        return solve
    if candidate == "qdldl":
        import qdldl

        factor = qdldl.Solver(sp.csc_matrix(matrix))
        return lambda b: np.column_stack([factor.solve(c) for c in b.T]) if b.ndim == 2 else factor.solve(b)
    raise ValueError(candidate)


def one(candidate: str, path: Path) -> dict:
    import scipy.sparse.linalg as spla

    from nlrom.fe.modal import default_shift

    stiffness, mass = load(path)
    sigma = default_shift(stiffness, mass)
    matrix = (stiffness - sigma * mass).tocsr()
    n = matrix.shape[0]
    start = time.perf_counter()
    solve = factorise(candidate, matrix)
    factor_s = time.perf_counter() - start
    rhs = np.random.default_rng(1).standard_normal((n, RIGHT_HAND_SIDES))
    start = time.perf_counter()
    x = solve(rhs)
    rhs_s = time.perf_counter() - start
    residual = float((np.linalg.norm(matrix @ x - rhs, axis=0) / np.linalg.norm(rhs, axis=0)).max())
    inverse = spla.LinearOperator((n, n), matvec=lambda v: solve(np.asarray(v, dtype=float).ravel()), dtype=float)
    start = time.perf_counter()
    eigenvalues = spla.eigsh(
        stiffness,
        k=MODES,
        M=mass,
        sigma=sigma,
        OPinv=inverse,
        which="LM",
        v0=np.random.default_rng(0).standard_normal(n),
        return_eigenvectors=False,
    )
    modes_s = time.perf_counter() - start
    frequencies = np.sort(np.sqrt(np.clip(eigenvalues, 0, None)) / (2 * np.pi))
    return {
        "candidate": candidate,
        "dofs": n,
        "factor_s": factor_s,
        "rhs_100_s": rhs_s,
        "residual": residual,
        "modes_20_s": modes_s,
        "frequencies_Hz": frequencies.tolist(),
        "peak_GiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20,
    }


def available(candidate: str) -> bool:
    module = {"superlu": "scipy", "cholmod": "cholespy", "qdldl": "qdldl"}.get(candidate, "pypardiso")
    try:
        __import__(module)
    except ImportError:
        return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="coarse,medium", help="comma-separated of " + ", ".join(SIZES))
    parser.add_argument("--candidates", default=",".join(CANDIDATES))
    parser.add_argument("--timeout", type=float, default=900, help="seconds per candidate and size")
    parser.add_argument("--one", nargs=2, metavar=("CANDIDATE", "NPZ"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one(args.one[0], Path(args.one[1]))))
        return
    with tempfile.TemporaryDirectory() as folder:
        for size in args.sizes.split(","):
            start = time.perf_counter()
            path = assemble(size, Path(folder))
            print(f"{size}: meshed and assembled in {time.perf_counter() - start:.0f} s", flush=True)
            reference = None
            for candidate in args.candidates.split(","):
                if not available(candidate):
                    print(f"  {candidate:8s} not installed")
                    continue
                try:
                    run = subprocess.run(
                        [sys.executable, __file__, "--one", candidate, str(path)],
                        capture_output=True,
                        text=True,
                        timeout=args.timeout,
                        check=True,
                    )
                except subprocess.TimeoutExpired:
                    print(f"  {candidate:8s} did not finish in {args.timeout:.0f} s")
                    continue
                except subprocess.CalledProcessError as err:
                    print(f"  {candidate:8s} failed: {err.stderr.strip().splitlines()[-1]}")
                    continue
                r = json.loads(run.stdout)
                f = np.array(r["frequencies_Hz"])
                f = f[f > 1.0]  # the elastic modes (the free body's six rigid ones are at 0)
                reference = f if reference is None else reference
                print(
                    f"  {candidate:8s} {r['dofs']:7d} DoFs: factorise {r['factor_s']:7.2f} s, 100 RHS "
                    f"{r['rhs_100_s']:6.2f} s (residual {r['residual']:.1e}), 20 modes {r['modes_20_s']:7.2f} s "
                    f"(max |df/f| vs first {np.abs(f / reference - 1).max():.1e}), peak {r['peak_GiB']:.2f} GiB",
                    flush=True,
                )


if __name__ == "__main__":
    main()
