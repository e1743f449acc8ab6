"""The sparse direct solver behind the large FE solves: MKL Pardiso where it is installed.

Measured on the std25 pinion in 3D (tet10, 275,400 DoFs, 2 cores): Pardiso (pypardiso)
factorises and solves 4 right-hand sides in 10 s at 10 GiB peak; SuperLU, scipy's default,
needs minutes and scales badly with the fill-in of 3D meshes. The 2D bodies (10^4..10^5 DoFs)
stay on SuperLU, which is fast there and bit-for-bit reproducible. pypardiso installs from
wheels on x86_64 (it needs MKL); elsewhere SuperLU is the fallback.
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


class DirectSolver:
    """One factorisation of a sparse matrix, reused for any number of right-hand sides.

    ``method``: ``"pardiso"``, ``"superlu"`` or ``"auto"`` (Pardiso when installed)."""

    def __init__(self, matrix, method: str = "auto"):
        if method not in ("auto", "pardiso", "superlu"):
            raise ValueError(f"method = {method!r}: allowed: auto, pardiso, superlu")
        if method == "auto":
            method = "pardiso" if pardiso_available() else "superlu"
        self.method = method
        if method == "pardiso":
            import pypardiso

            self._matrix = sp.csr_matrix(matrix)
            self._matrix.sort_indices()
            self._pardiso = pypardiso.PyPardisoSolver()
            self._pardiso.factorize(self._matrix)
        else:
            self._lu = spla.splu(sp.csc_matrix(matrix))

    def solve(self, rhs) -> np.ndarray:
        rhs = np.asarray(rhs, dtype=float)
        if self.method == "pardiso":
            return self._pardiso.solve(self._matrix, rhs)
        return self._lu.solve(rhs)
