"""Sweeps: many points of one base case on Dask (docs/sweeps.md).

``spec`` parses sweep files and expands them into points (full cases, written out and hashed),
``runners`` is what a worker runs (the shared ROM per geometry, one point), ``execute`` sends the
points to a Dask cluster and follows them, ``catalogue`` writes the table of every point's
inputs and headline results. The figures of ``nlrom sweep-report`` are in
:mod:`nlrom.sweep.figures`.

    spec = load_sweep("cases/sweeps/demo_torque_web.toml")
    outcome = run_sweep(spec)                        # LocalCluster on this machine's cores
    outcome = run_sweep(spec, scheduler="tcp://head:8786")
"""

from nlrom.io.catalogue import read_catalogue
from nlrom.sweep.catalogue import write_catalogue
from nlrom.sweep.execute import SweepOutcome, default_output, run_sweep
from nlrom.sweep.spec import Point, SweepError, SweepSpec, expand_points, load_sweep, parse_sweep

__all__ = [
    "Point",
    "SweepError",
    "SweepOutcome",
    "SweepSpec",
    "default_output",
    "expand_points",
    "load_sweep",
    "parse_sweep",
    "read_catalogue",
    "run_sweep",
    "write_catalogue",
]
