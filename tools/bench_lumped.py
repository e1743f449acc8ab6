"""Speed of the numba lumped integrator against scipy solve_ivp on the same run.

Run: ``python tools/bench_lumped.py [--repeats N]``. The run is the [Backside-6DOF] pair at
12000 rpm rising at 500 rad/s^2 for 5 ms (contact loss and back-side impacts, ~60 gap-edge
crossings): the kernel with RK4 at dt = 1 us and edge location, against the full 6-DOF by
DOP853 at rtol 1e-9 with events at the gap edges and max_step 1 us (the step that catches
every short excursion, as in tests/test_lumped_model.py), and also without max_step. Prints the machine, the median
wall times and their ratio, and the agreement of the two runs.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from nlrom.case import load_case
from nlrom.lumped.model import helical_pair_model, simulate
from nlrom.lumped.reference import solve_ivp_reference

ROOT = Path(__file__).resolve().parents[1]


def _median_time(function, repeats):
    times, value = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    model = helical_pair_model(load_case(ROOT / "cases" / "helical_backside.toml"))
    speed, alpha, duration, dt = 12000 * math.pi / 30, 500.0, 0.005, 1e-6
    simulate(model, 1e-4, dt, speed_start=speed)  # compile / load the cache outside the timing

    def kernel_run():
        return simulate(model, duration, dt, speed_start=speed, acceleration=alpha, record_every=10)

    kernel_time, result = _median_time(kernel_run, max(args.repeats, 5))

    def reference_run():
        return solve_ivp_reference(
            model, duration, result.state[0], result.time, speed_start=speed, acceleration=alpha, rtol=1e-9, max_step=dt
        )

    reference_time, (reference, events) = _median_time(reference_run, args.repeats)
    error = np.max(np.abs(result.dte - reference)) / np.max(np.abs(reference))
    free_time, (free, free_events) = _median_time(
        lambda: solve_ivp_reference(
            model, duration, result.state[0], result.time, speed_start=speed, acceleration=alpha, rtol=1e-9
        ),
        args.repeats,
    )
    free_error = np.max(np.abs(result.dte - free)) / np.max(np.abs(free))
    print(
        f"machine: {platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores, "
        f"{platform.system()} {platform.release()}, python {platform.python_version()}"
    )
    print(
        f"run: [Backside-6DOF] pair, 12000 rpm + 500 rad/s2, {duration * 1e3:g} ms, {result.events} gap-edge crossings "
        f"(solve_ivp: {len(events)})"
    )
    print(f"numba RK4 dt = {dt * 1e6:g} us     median {kernel_time * 1e3:9.2f} ms")
    print(f"solve_ivp DOP853 rtol 1e-9  median {reference_time * 1e3:9.2f} ms")
    print(
        f"speed ratio solve_ivp / numba: {reference_time / kernel_time:.0f}x   "
        f"(max DTE difference {error:.2e} of max |DTE|)"
    )
    print(
        f"solve_ivp without max_step      median {free_time * 1e3:9.2f} ms, ratio {free_time / kernel_time:.0f}x, "
        f"{len(free_events)} crossings found, DTE difference {free_error:.2e} (its steps can be longer than a "
        f"short excursion across a gap edge and miss it: over 10 ms it found 91 of 119)"
    )


if __name__ == "__main__":
    main()
