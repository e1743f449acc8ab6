"""Independent runs of a lumped analysis (speeds, frequencies, grid points) on the local cores.

:func:`parallel_map` makes each item one Dask task (``dask.delayed``, as the sweeps of
:mod:`nlrom.sweep` are Dask tasks) and computes them on Dask's process scheduler with
``workers`` processes; ``dask.compute`` returns the results in the order of the items. Workers
are forked where the platform allows it (a script without an ``if __name__ == "__main__"``
guard then works, and the compiled kernels are inherited), else spawned. Every worker runs
with ``NUMBA_NUM_THREADS=1`` (set in the environment before the pool starts and again in the
worker), so two workers use two cores and no more; the lumped kernels are serial anyway. Each
run is deterministic and the same code runs in and out of the pool, so the results are
bit-identical to a serial run (``workers=1`` runs in this process); a test holds this.
"""

from __future__ import annotations

import multiprocessing
import os
from typing import Callable, Iterable

DEFAULT_WORKERS = 2


def _worker_init() -> None:
    os.environ["NUMBA_NUM_THREADS"] = "1"
    os.environ.setdefault("MPLBACKEND", "Agg")


def parallel_map(function: Callable, items: Iterable, workers: int = DEFAULT_WORKERS) -> list:
    """``[function(item) for item in items]``, computed by ``workers`` processes.

    ``function`` must be a module-level callable (picklable, as must the items and results)."""
    items = list(items)
    if workers <= 1 or len(items) <= 1:
        return [function(item) for item in items]
    import dask

    tasks = [dask.delayed(function, pure=False)(item) for item in items]
    context = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    previous = os.environ.get("NUMBA_NUM_THREADS")
    os.environ["NUMBA_NUM_THREADS"] = "1"  # inherited by the spawned interpreters before numba loads
    try:
        with dask.config.set({"multiprocessing.context": context}):
            return list(
                dask.compute(
                    *tasks,
                    scheduler="processes",
                    num_workers=min(workers, len(items)),
                    initializer=_worker_init,
                    chunksize=max(1, len(items) // (8 * workers)),
                )
            )
    finally:
        if previous is None:
            os.environ.pop("NUMBA_NUM_THREADS", None)
        else:
            os.environ["NUMBA_NUM_THREADS"] = previous
