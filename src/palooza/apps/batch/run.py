"""Running a plan on Dask distributed: one task per shot and step, the steps of a shot
chained by their dependencies, independent shots in parallel.

A task runs the step's palooza command line in the worker's process, exactly as a shell
loop would (the command-line entry point is handed in by the ``batch`` command, so the
bytes written are the command's own), with ``--skip-unchanged`` so a step whose output
already records the same input hash is not run again. Failures stay in their shot: a
failed step is a record with its one-line error, its dependants are not run, the
other shots go on. A worker that dies mid-task leaves no partial file (outputs are
written to a temporary file and renamed) and Dask runs the task again elsewhere.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import tempfile
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from palooza.io import progress

if TYPE_CHECKING:
    from distributed import Client, Future

    from palooza.apps.batch.plan import Plan, Step

# The palooza entry point: runs a command line and exits with its status.
Entry = Callable[[list[str]], object]

# How a step ended: ran and wrote, found up to date, failed its --fail-above check,
# failed, or was not run because an earlier step of its shot did not succeed.
OK, UP_TO_DATE, FAILED_CHECK, ERROR, BLOCKED = "ok", "up-to-date", "failed-check", "error", \
    "blocked"
GOOD = (OK, UP_TO_DATE)


@dataclass
class StepResult:
    shot: str
    step: str
    status: str
    error: str | None = None
    seconds: float = 0.0
    output: str | None = None
    report: dict | None = None
    argv: list[str] = field(default_factory=list)
    worker: str | None = None


def _last_line(text):
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    line = lines[-1] if lines else "failed with no message"
    return line.removeprefix("error: ")


def _read_report(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def _stamp(path):
    """(mtime, size) of a file, None if absent: tells whether a command rewrote it."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_mtime_ns, st.st_size


def _sweep_temporaries(target):
    """Remove what a killed writer left of ``target``: the temporary files beside it
    that :func:`palooza.io.atomic.atomic_path` names ``.<stem>.*<suffix>``. Only this
    task writes ``target``, so none of them is being written now."""
    target = Path(target)
    for stale in target.parent.glob(f".{target.stem}.*{target.suffix}"):
        with contextlib.suppress(OSError):
            stale.unlink()


def run_step(entry: Entry, shot: str, step: str, argv: list[str], outputs: Sequence[Path],
             upstream: StepResult | None = None) -> StepResult:
    """Run one step's command line with ``entry`` (the ``palooza`` entry point, which
    exits with the command's status) in this process; returns a :class:`StepResult`.

    upstream: the previous step's result; when it did not succeed this step is blocked.
    outputs: the files the step writes (its layer or picture, then its report).
    """
    if upstream is not None and upstream.status not in GOOD:
        return StepResult(shot, step, BLOCKED, f"not run: {upstream.step} {upstream.status}",
                          argv=argv)
    for target in outputs:
        _sweep_temporaries(target)
    out, err = io.StringIO(), io.StringIO()
    before = _stamp(outputs[-1])
    start = time.perf_counter()
    code = 0
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            entry(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except Exception as exc:  # a bug, not bad input: still only this shot's failure
            code = -1
            print(f"error: internal error: {type(exc).__name__}: {exc}", file=err)
    seconds = time.perf_counter() - start
    report = _read_report(outputs[-1])
    if code == 0:
        # A command that runs always writes its report; one skipped as up to date
        # leaves the earlier report (or none) as it was.
        status = OK if _stamp(outputs[-1]) != before else UP_TO_DATE
        error = None
    else:
        # Exit status 3 is a --fail-above check (see palooza.apps.cli.report.CheckFailed).
        status = FAILED_CHECK if code == 3 and report and report["status"] == FAILED_CHECK \
            else ERROR
        error = _last_line(err.getvalue())
    return StepResult(shot, step, status, error, seconds, str(outputs[0]), report, argv,
                      worker=f"{os.uname().nodename}:{os.getpid()}")


@contextlib.contextmanager
def connect(scheduler: str | None = None, workers: int | None = None) -> Iterator[Client]:
    """A Dask client: to the scheduler at ``scheduler`` with this palooza shipped to its
    workers, or to a new LocalCluster of ``workers`` processes (default: one per core)
    with one thread each."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            ship_package(client)
            yield client
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        yield client


def ship_package(client: Client) -> None:
    """Upload this palooza (its Python sources, zipped) to every worker, as Dask's
    ``Client.upload_file`` documents, so workers run the same code as the client."""
    import palooza

    source = Path(palooza.__file__).parent
    with tempfile.TemporaryDirectory(prefix="palooza-ship-") as tmp:
        staging = Path(tmp) / "pkg" / "palooza"
        shutil.copytree(source, staging, ignore=shutil.ignore_patterns(
            "__pycache__", "static", "*.pyc"))
        archive = shutil.make_archive(str(Path(tmp) / "palooza"), "zip", Path(tmp) / "pkg")
        client.upload_file(archive)


def submit(client: Client, plan: Plan, entry: Entry,
           force: bool = False) -> list[tuple[Path, Step, Future[StepResult]]]:
    """Submit every (shot, step) of ``plan``; returns ``[(shot, step, future)]`` in plan
    order. A step depends on its shot's previous step."""
    tasks: list[tuple[Path, Step, Future[StepResult]]] = []
    run_id = uuid.uuid4().hex[:8]  # keys of an earlier run may still name its results
    for shot in plan.shots:
        source, previous = shot, None
        for step in plan.steps:
            argv = plan.argv(shot, step, source, force)
            out = plan.output_of(shot, step)
            outputs = [out if step.writes_layer else out.with_suffix(".png"),
                       out.with_suffix(".json")]
            future = client.submit(run_step, entry, str(shot), step.name, argv, outputs,
                                   previous, key=f"{step.name}-{shot.stem}-{len(tasks)}-{run_id}",
                                   pure=False)
            tasks.append((shot, step, future))
            previous = future
            if step.writes_layer:
                source = out
    return tasks


def collect(tasks: Sequence[tuple[Path, Step, Future[StepResult]]]) -> list[StepResult]:
    """Wait for every task, with a progress bar on a terminal; returns the
    :class:`StepResult` of each, in plan order. A task Dask gave up on (its worker died
    too often) is an error, and the steps after it are blocked."""
    from distributed import as_completed

    futures = [f for _, _, f in tasks]
    for _ in progress.bar(as_completed(futures), "batch", min_items=2, total=len(futures)):
        pass
    results: list[StepResult] = []
    failed: dict[Path, str] = {}
    for shot, step, future in tasks:
        try:
            result = future.result()
        except Exception as exc:
            if shot in failed:
                result = StepResult(str(shot), step.name, BLOCKED,
                                    f"not run: {failed[shot]} {ERROR}")
            else:
                failed[shot] = step.name
                result = StepResult(str(shot), step.name, ERROR,
                                    f"{type(exc).__name__}: {_last_line(str(exc))}")
        results.append(result)
    return results


def run_plan(plan: Plan, entry: Entry, client: Client | None = None, scheduler: str | None = None,
             workers: int | None = None, force: bool = False) -> tuple[list[StepResult], float]:
    """Run ``plan`` and return ``(results, seconds)``. client: an existing Dask client;
    else one from :func:`connect` (``scheduler``, ``workers``)."""
    start = time.perf_counter()
    if client is None:
        with connect(scheduler, workers) as own:
            results = collect(submit(own, plan, entry, force))
    else:
        results = collect(submit(client, plan, entry, force))
    return results, time.perf_counter() - start
