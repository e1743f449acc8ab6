"""The sparse direct solver behind the large FE solves: MKL Pardiso where it is installed.

Measured by ``python tools/bench_solver.py`` on the hcr_spur gear in 3D (tet10, 295,218 DoFs,
2 cores, A = K - sigma M symmetric positive definite; docs/validation.md): factorisation,
100 right-hand sides and 20 shift-invert modes take 57.6 / 15.1 / 34.0 s with SuperLU (5.2 GiB
peak), 3.8 / 11.0 / 34.7 s with Pardiso for a symmetric positive definite matrix (Cholesky of
the upper triangle, 3.9 GiB), 7.6 / 13.0 / 46.2 s with Pardiso's general LU, 36.2 / 8.2 /
23.2 s with CHOLMOD (cholespy, 3.2 GiB) and 76.9 / 45.2 / 39.6 s with QDLDL. Pardiso is the
choice: 15 times SuperLU's factorisation at three quarters of its memory, solves on a par
with the others, and a wheel on x86_64 (with MKL); CHOLMOD's faster solves do not make up
for its factorisation in a build that factorises each body once or twice. The 2D bodies
(10^4..10^5 DoFs) stay on SuperLU, which is fast there and bit-for-bit reproducible;
elsewhere SuperLU is the fallback.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def pardiso_available() -> bool:
    try:
        import pypardiso  # noqa: F401
    except ImportError:
        return False
    return True


#: systems from this many DoFs on go to Pardiso under ``method="auto"`` (the 3D bodies)
LARGE_SYSTEM_DOFS = 100_000


class DirectSolver:
    """One factorisation of a sparse matrix, reused for any number of right-hand sides.

    ``method``: ``"pardiso"``, ``"superlu"`` or ``"auto"`` (Pardiso when installed and the
    matrix has at least ``large_from`` rows, else SuperLU). ``positive_definite``: the matrix
    is symmetric positive definite, and Pardiso factorises its upper triangle by Cholesky
    (half the work of its LU)."""

    def __init__(self, matrix, method: str = "auto", positive_definite: bool = False, large_from: int = 0):
        if method not in ("auto", "pardiso", "superlu"):
            raise ValueError(f"method = {method!r}: allowed: auto, pardiso, superlu")
        if method == "auto":
            method = "pardiso" if pardiso_available() and matrix.shape[0] >= large_from else "superlu"
        self.method = method
        if method == "pardiso":
            import pypardiso

            self._pardiso = pypardiso.PyPardisoSolver()
            if positive_definite:
                self._pardiso.set_matrix_type(2)
                matrix = sp.triu(matrix)
            self._matrix = sp.csr_matrix(matrix)
            self._matrix.sort_indices()
            self._pardiso.factorize(self._matrix)
        else:
            self._lu = spla.splu(sp.csc_matrix(matrix))

    def solve(self, rhs) -> np.ndarray:
        rhs = np.asarray(rhs, dtype=float)
        if self.method == "pardiso":
            return self._pardiso.solve(self._matrix, rhs)
        return self._lu.solve(rhs)
