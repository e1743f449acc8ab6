"""Running a sweep on Dask (dask.distributed).

:func:`run_sweep` expands the sweep, writes every point's case, skips the points whose result
is already complete (and, unless ``retry_failed``, those that failed before), and sends the rest
to a Dask cluster: a ``LocalCluster`` on this machine's cores by default (``workers`` processes,
one thread each, numba and BLAS on one thread), or the existing cluster at ``scheduler``
(``tcp://HOST:PORT``; its workers need the same nlrom installation and the sweep folder on a
shared file system).

Task graph: one ``sweep-rom`` task per distinct NL-ROM geometry (the ROM inputs hash), run first;
every ``sweep-point`` task of that geometry depends on it, so the mesh, FE and ROM are computed
once per geometry, never once per point, and no two workers build the same ROM. The Dask
dashboard's progress panel shows both task groups; the terminal shows a tqdm bar over the
points with done / running / failed counts and the ETA. At the end (and when interrupted) the
catalogue is written from the result files. Dask's own log records below ERROR are dropped while
a sweep runs (:func:`quiet_dask_logs`; ``dask_logs=True``, ``nlrom --debug sweep``, lets them
through); without a dashboard the LocalCluster serves no HTTP at all.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import re
import threading
import time
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple

from nlrom.errors import NlromInputError
from nlrom.sweep.catalogue import write_catalogue
from nlrom.io.integrity import file_of_case
from nlrom.sweep.runners import PointTask, failure_path, prepare_geometry, run_point
from nlrom.sweep.spec import Point, SweepSpec, expand_points, write_points

DEFAULT_WORKERS = 2
SCHEDULER_ADDRESS = re.compile(r"^(tcp|tls|ucx|ws|wss)://[^\s:/]+(:\d+)?$")
#: the loggers of Dask and of the libraries its scheduler runs on (:func:`quiet_dask_logs`)
DASK_LOGGERS = ("distributed", "dask", "bokeh", "tornado")


@dataclass
class SweepOutcome:
    """What one invocation did: ``ran`` points computed now, ``skipped`` found complete."""

    name: str
    output: Path
    points: list[Point]
    statuses: dict[str, dict] = field(default_factory=dict)  #: point hash -> record of this invocation
    ran: int = 0
    skipped: int = 0
    catalogue: list[Path] = field(default_factory=list)
    rows: list[dict] = field(default_factory=list)
    dashboard: str | None = None
    wall_s: float = 0.0

    @property
    def done(self) -> int:
        return sum(r["status"] == "done" for r in self.rows)

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if r["status"] == "failed"]

    def summary(self) -> dict:
        return {
            "sweep": self.name,
            "output": str(self.output),
            "points": len(self.points),
            "done": self.done,
            "failed": len(self.failed),
            "pending": sum(r["status"] == "pending" for r in self.rows),
            "ran": self.ran,
            "skipped": self.skipped,
            "catalogue": [str(p) for p in self.catalogue],
            "dashboard": self.dashboard,
            "wall_s": self.wall_s,
            "failures": [{"index": r["index"], "point": r["point"], "error": r["error"]} for r in self.failed],
        }


def default_output(spec: SweepSpec) -> Path:
    return Path("results") / "sweeps" / spec.name


def check_scheduler(address: str) -> str:
    if not SCHEDULER_ADDRESS.match(address):
        raise NlromInputError(
            f"--scheduler {address!r}: allowed: a Dask scheduler address tcp://HOST:PORT "
            "(as printed by `dask scheduler`)"
        )
    return address


@contextlib.contextmanager
def quiet_dask_logs(level: int = logging.ERROR):
    """Dask's own log records below ``level`` dropped for the context (its loggers raised to it,
    never lowered, then restored), and its warning that the dashboard's port is taken (the link
    printed says where it is)."""
    import distributed  # noqa: F401 - its import sets its loggers' levels: raise them after it

    names = {n for n in logging.root.manager.loggerDict if n.split(".")[0] in DASK_LOGGERS} | set(DASK_LOGGERS)
    saved = {}
    for name in sorted(names):  # parents first: a child that inherits stays as it is
        logger = logging.getLogger(name)
        if logger.getEffectiveLevel() < level:
            saved[logger] = logger.level
            logger.setLevel(level)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Port .* is already in use")
            yield
    finally:
        for logger, old in saved.items():
            logger.setLevel(old)


async def _close_http_server(cluster) -> None:
    """Close the HTTP server of a LocalCluster's scheduler (it starts one even without a
    dashboard) and take it off the services the scheduler and the cluster list."""
    cluster.scheduler.http_server.stop()
    cluster.scheduler.services.pop("dashboard", None)
    cluster.scheduler_info["services"].pop("dashboard", None)  # what cluster.dashboard_link reads


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int = DEFAULT_WORKERS, dashboard_address: str | None = ":8787"):
    """A ``distributed.Client`` on the cluster at ``scheduler`` or on a new ``LocalCluster``
    (``workers`` processes, one thread each; ``dashboard_address`` None: no dashboard and no
    HTTP server at all); yields ``(client, dashboard_link)``."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is not None:
        check_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as err:
            raise NlromInputError(
                f"--scheduler {scheduler}: no Dask scheduler answers there ({err}); start one "
                "with `dask scheduler` and workers with `dask worker tcp://HOST:8786`"
            ) from None
        with client:
            yield client, client.dashboard_link
        return
    if not 1 <= workers <= 256:
        raise NlromInputError(f"--workers {workers}: allowed: 1 to 256")
    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    environ.update(NUMBA_NUM_THREADS=1, OMP_NUM_THREADS=1, MKL_NUM_THREADS=1, OPENBLAS_NUM_THREADS=1, MPLBACKEND="Agg")
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=dashboard_address,
            # without a dashboard the scheduler's HTTP server takes a free loopback port, closed at once
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"} if dashboard_address is None else None,
            silence_logs=logging.ERROR,
        )
    if dashboard_address is None:
        cluster.sync(_close_http_server, cluster)
    with cluster, Client(cluster) as client:
        yield client, cluster.dashboard_link or None


def plan(spec: SweepSpec, output: Path) -> list[Point]:
    """Expand the sweep and write the point files (also what ``--dry-run`` does)."""
    points = expand_points(spec)
    write_points(spec, points, output)
    return points


def point_task(spec: SweepSpec, point: Point, output: Path, topic: str | None) -> PointTask:
    """The worker's description of a (valid, written) point, with absolute paths."""
    return PointTask(
        index=point.index,
        point=point.hash,
        study=spec.study,
        case_file=str(point.case_file.resolve()),
        result_file=str((output / "results" / f"{point.hash}.h5").resolve()),
        torque=point.torque,
        preprocessing_dir=str((output / "preprocessing" / point.geometry).resolve()) if point.geometry else None,
        label=point.label(),
        topic=topic,
    )


class _Progress:
    """tqdm bar over the points with done / running / failed counts (fed by worker events)."""

    def __init__(self, total: int, enabled: bool, roms: int):
        from tqdm import tqdm

        self.lock = threading.Lock()
        self.counts = {"done": 0, "running": 0, "failed": 0}
        self.roms = {"total": roms, "done": 0}
        self.bar = tqdm(total=total, unit="point", dynamic_ncols=True, disable=not enabled, desc="sweep")
        self.refresh()

    def refresh(self) -> None:
        postfix = dict(self.counts)
        if self.roms["total"]:
            postfix["rom"] = f"{self.roms['done']}/{self.roms['total']}"
        self.bar.set_postfix(postfix, refresh=True)

    def event(self, event) -> None:  # called on the client's event loop
        message = event[1] if isinstance(event, tuple) else event
        with self.lock:
            if message.get("kind") == "point":
                self.counts["running"] += 1 if message.get("state") == "start" else -1
                self.counts["running"] = max(self.counts["running"], 0)
            elif message.get("state") == "end":
                self.roms["done"] += 1
            self.refresh()

    def finished(self, record: dict) -> None:
        with self.lock:
            self.counts["done" if record["status"] == "done" else "failed"] += 1
            self.bar.update(1)
            self.refresh()

    def close(self) -> None:
        self.bar.close()


def run_sweep(
    spec: SweepSpec,
    output: Path | str | None = None,
    scheduler: str | None = None,
    workers: int = DEFAULT_WORKERS,
    retry_failed: bool = False,
    progress: bool = True,
    cache_dir: str | Path | None = "meshes",
    dashboard_address: str | None = ":8787",
    client=None,
    message: Callable[[str], None] | None = None,
    dask_logs: bool = False,
) -> SweepOutcome:
    """Run the sweep's points not yet done (see the module docstring); returns the outcome with
    the catalogue written. ``client``: an existing ``distributed.Client`` to use as it is;
    ``dask_logs``: let Dask's own log records through (by default only its errors,
    :func:`quiet_dask_logs`)."""
    start = time.perf_counter()
    output = Path(output) if output is not None else default_output(spec)
    message = message or (lambda text: None)
    points = plan(spec, output)
    outcome = SweepOutcome(spec.name, output, points)
    tasks, failed_before = {}, 0
    for p in points:
        if p.error is not None:
            continue
        task = point_task(spec, p, output, None)
        if file_of_case(task.result_file, p.case.inputs_hash):
            outcome.skipped += 1
        elif failure_path(task.result_file).exists() and not retry_failed:
            failed_before += 1  # reported from its record; --retry-failed runs it again
        else:
            tasks[p.hash] = (p, task)
    try:
        if tasks:
            cluster = _Cluster(scheduler, workers, dashboard_address, client, dask_logs)
            _run_tasks(spec, tasks, outcome, output, cluster, cache_dir, progress, message, failed_before)
    finally:  # after the cluster is closed, so that points finished while it stopped are counted too
        outcome.rows, outcome.catalogue = write_catalogue(spec, points, output, outcome.statuses)
    outcome.wall_s = time.perf_counter() - start
    return outcome


class _Cluster(NamedTuple):
    """Where the sweep's tasks run (:func:`run_sweep`'s arguments of the same names)."""

    scheduler: str | None
    workers: int
    dashboard_address: str | None
    client: object
    dask_logs: bool


def _connect(stack: contextlib.ExitStack, cluster: _Cluster, outcome, message):
    """The Dask client of ``cluster`` (a LocalCluster where no scheduler or client is given),
    closed with ``stack``; its dashboard goes to ``outcome.dashboard``."""
    if not cluster.dask_logs:  # entered first, so that the cluster's shutdown is quiet too
        stack.enter_context(quiet_dask_logs())
    if cluster.client is not None:
        outcome.dashboard = cluster.client.dashboard_link
        return cluster.client
    client, outcome.dashboard = stack.enter_context(
        dask_client(cluster.scheduler, cluster.workers, cluster.dashboard_address)
    )
    if cluster.scheduler is None:
        board = (
            ""
            if outcome.dashboard is None
            else f"; dashboard {outcome.dashboard}"
            + ("" if _has_dashboard() else " (served only with bokeh>=3.1 installed)")
        )
        message(f"Dask LocalCluster: {cluster.workers} workers x 1 thread{board}")
    else:
        message(f"Dask scheduler {cluster.scheduler}: {len(client.nthreads())} workers; dashboard {outcome.dashboard}")
    return client


def _run_tasks(spec, tasks, outcome, output, cluster, cache_dir, progress, message, failed_before) -> None:
    """Connect (or start a LocalCluster), run the tasks, fill ``outcome.statuses``."""
    token = uuid.uuid4().hex[:8]
    topic = f"nlrom-sweep-{token}"
    tasks = {key: (p, dataclasses.replace(task, topic=topic)) for key, (p, task) in tasks.items()}
    groups = {p.geometry: p for p, _ in tasks.values() if p.geometry}
    with contextlib.ExitStack() as stack:
        client = _connect(stack, cluster, outcome, message)
        message(
            f"{spec.name}: {len(outcome.points)} points, {outcome.skipped} done before, "
            + (f"{failed_before} failed before (--retry-failed runs them), " if failed_before else "")
            + f"{len(tasks)} to run, {len(groups)} ROM geometries to prepare"
        )
        bar = _Progress(len(tasks), progress, len(groups))
        client.subscribe_topic(topic, bar.event)
        try:
            _execute(client, tasks, groups, output, cache_dir, token, topic, bar, outcome.statuses)
        finally:
            with contextlib.suppress(Exception):
                client.unsubscribe_topic(topic)
            bar.close()
            outcome.ran = len(outcome.statuses)


def _has_dashboard() -> bool:
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


def _execute(client, tasks, groups, output, cache_dir, token, topic, bar, records: dict) -> None:
    """Submit the ROM and point tasks and follow them to the end, putting each point's record
    into ``records`` (by point hash) as it arrives."""
    from distributed import as_completed

    cache = str(Path(cache_dir).resolve()) if cache_dir else None
    roms = {
        key: client.submit(
            prepare_geometry,
            str(p.case_file.resolve()),
            str((output / "preprocessing" / key).resolve()),
            cache,
            topic,
            key=f"sweep-rom-{key}-{token}",
            pure=False,
            priority=10,
        )
        for key, p in groups.items()
    }
    futures = {}
    for point_hash, (p, task) in tasks.items():
        dependency = roms.get(p.geometry)
        future = client.submit(run_point, task, dependency, key=f"sweep-point-{point_hash}-{token}", pure=False)
        futures[future] = point_hash
    try:
        for future in as_completed(list(futures)):
            point_hash = futures[future]
            try:
                record = future.result()
            except Exception as err:  # lost worker, cancelled task: not kept, so the next run retries it
                from nlrom.sweep.runners import error_text

                record = {
                    "point": point_hash,
                    "status": "failed",
                    "error": "not run: " + error_text(err),
                    "wall_s": 0.0,
                }
            records[point_hash] = record
            bar.finished(record)
    except BaseException:
        client.cancel(list(futures) + list(roms.values()))
        raise
