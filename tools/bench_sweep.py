"""Speed-up of a sweep on Dask workers over running its points one after another.

An 8-point torque sweep of the demo pair (constant 600 rpm, ``--duration`` (1.5) s of simulated time
per point, one shared ROM) is run (a) serially in this process, point after point, with the same
functions a worker calls, and (b) by ``nlrom.sweep.run_sweep`` on a LocalCluster of ``--workers``
processes (one thread each), ``--repeats`` times each after one untimed warm-up of both. Prints
the machine and its load average, each time with the CPU share the runs got (below 100 %: other
work took the cores), the medians, the speed-up (ratio of the medians,
cluster start excluded and included; ratio of the best times, the least disturbed by other
work), and checks that both ways give bit-identical DTE.

    python tools/bench_sweep.py [--points 8] [--workers 2] [--repeats 3] [--duration 1.5]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def sweep_text(points: int, duration: float) -> str:
    torques = [10.0 * (k + 1) for k in range(points)]
    return f"""[sweep]
base = "{ROOT / "cases" / "demo.toml"}"
name = "bench_sweep"
[set]
"manoeuvre.kind" = "constant"
"manoeuvre.speed_start_rpm" = 600.0
"manoeuvre.speed_end_rpm" = 600.0
"manoeuvre.duration_s" = {duration}
[parameters]
torque_Nm = {torques}
"""


def _cpu_seconds() -> float:
    """CPU time of this process (user + system)."""
    return time.process_time()


def serial(spec, output: Path, cache: str) -> float:
    """Every point in this process, one after another (what a worker does, without Dask)."""
    from nlrom.sweep.execute import plan, point_task
    from nlrom.sweep.runners import prepare_geometry, run_point

    start = time.perf_counter()
    points = plan(spec, output)
    geometry = {}
    for p in points:
        if p.geometry not in geometry:
            geometry[p.geometry] = prepare_geometry(
                str(p.case_file.resolve()), str((output / "preprocessing" / p.geometry).resolve()), cache
            )
        record = run_point(point_task(spec, p, output, topic=None), geometry[p.geometry])
        if record["status"] != "done":
            raise SystemExit(f"point {p.index} failed: {record['error']}")
    return time.perf_counter() - start


def parallel(spec, output: Path, cache: str, client) -> float:
    from nlrom.sweep import run_sweep

    start = time.perf_counter()
    outcome = run_sweep(spec, output, client=client, progress=False, cache_dir=cache)
    if outcome.done != len(outcome.points):
        raise SystemExit(f"sweep failed: {outcome.summary()['failures']}")
    return time.perf_counter() - start


def identical(a: Path, b: Path) -> bool:
    import h5py
    import numpy as np

    for result in sorted((a / "results").glob("*.h5")):
        with h5py.File(result) as x, h5py.File(b / "results" / result.name) as y:
            if not np.array_equal(x["dte_m"][()], y["dte_m"][()]):
                return False
    return True


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=8)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--duration", type=float, default=1.5, help="simulated seconds per point (default 1.5)")
    parser.add_argument("--mesh-dir", default=str(ROOT / "meshes"), help="ROM cache (the demo ROM is built once)")
    args = parser.parse_args()

    import dask
    from distributed import Client, LocalCluster

    from nlrom.case import load_case
    from nlrom.reduction.rom import reduced_model
    from nlrom.sweep import parse_sweep

    print(
        f"machine: {platform.machine()}, {len(os.sched_getaffinity(0))} cores (nproc), "
        f"Python {platform.python_version()}, dask {dask.__version__}; load average before "
        + ", ".join(f"{v:.2f}" for v in os.getloadavg())
    )
    reduced_model(load_case(ROOT / "cases" / "demo.toml"), None, args.mesh_dir)  # the shared ROM, outside the timing
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        tmp = Path(tmp)
        spec_file = tmp / "bench_sweep.toml"
        spec_file.write_text(sweep_text(args.points, args.duration))
        spec = parse_sweep(spec_file.read_text(), str(spec_file))
        warm_file = tmp / "warm.toml"
        warm_file.write_text(sweep_text(args.workers, 1.0))
        warm = parse_sweep(warm_file.read_text(), str(warm_file))
        start = time.perf_counter()
        environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}), NUMBA_NUM_THREADS=1)
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        with cluster, Client(cluster) as client:
            client.wait_for_workers(args.workers)
            startup = time.perf_counter() - start
            serial(warm, tmp / "warm_serial", args.mesh_dir)
            parallel(warm, tmp / "warm_parallel", args.mesh_dir, client)
            serial_s, parallel_s = [], []
            for k in range(args.repeats):
                cpu = _cpu_seconds()
                serial_s.append(serial(spec, tmp / f"serial_{k}", args.mesh_dir))
                serial_share = (_cpu_seconds() - cpu) / serial_s[-1]
                cpu = sum(client.run(_cpu_seconds).values())
                parallel_s.append(parallel(spec, tmp / f"parallel_{k}", args.mesh_dir, client))
                parallel_share = (sum(client.run(_cpu_seconds).values()) - cpu) / (args.workers * parallel_s[-1])
                print(
                    f"  repeat {k + 1}: serial {serial_s[-1]:.2f} s (CPU {100 * serial_share:.0f} % of one core), "
                    f"{args.workers} workers {parallel_s[-1]:.2f} s (CPU {100 * parallel_share:.0f} % of "
                    f"{args.workers} cores)",
                    flush=True,
                )
        same = identical(tmp / "serial_0", tmp / "parallel_0")
    ms, mp = statistics.median(serial_s), statistics.median(parallel_s)
    print(f"{args.points} points x {args.duration:g} s at 600 rpm (demo, one shared ROM), {args.repeats} repeats")
    print(f"  serial, one after another in this process: median {ms:.2f} s ({ms / args.points:.2f} s per point)")
    print(f"  sweep on a LocalCluster of {args.workers} workers x 1 thread: median {mp:.2f} s")
    print(
        f"  speed-up: {ms / mp:.2f}x (cluster start {startup:.2f} s excluded; {ms / (mp + startup):.2f}x with it); "
        f"best of each: {min(serial_s) / min(parallel_s):.2f}x"
    )
    print(f"  DTE of serial and parallel runs bit-identical: {same}")
    print(
        "  load average after "
        + ", ".join(f"{v:.2f}" for v in os.getloadavg())
        + " (other work on the cores slows the 2-worker runs first)"
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
