"""Running a plan on Dask distributed: one task per shot and step, the steps of a shot
chained by their dependencies, independent shots in parallel.

A task runs the step's palooza command line in the worker's process, exactly as a shell
loop would (the command-line entry point is handed in by the ``batch`` command, so the
bytes written are the command's own), with ``--skip-unchanged`` so a step whose output
already records the same input hash is not run again. The leading up-to-date steps of
each shot are found before anything is submitted, by the commands' own check (also
handed in), so a re-run of an unchanged plan starts no cluster at all. Failures stay in
their shot: a failed step is a record with its one-line error, its dependants are not
run, the other shots go on. A worker that dies mid-task leaves no partial file (outputs
are written to a temporary file and renamed) and Dask runs the task again elsewhere.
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
from typing import TYPE_CHECKING, Any

from palooza.io import progress
from palooza.usd import provenance

if TYPE_CHECKING:
    from distributed import Client, Future

    from palooza.apps.batch.plan import Plan, Step


# The palooza entry point: runs a command line and exits with its status.
Entry = Callable[[list[str]], object]
# The commands' up-to-date check: (click command, argv, shared files) -> up to date.
UpToDate = Callable[[Any, list[str], provenance.Files], bool]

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


if TYPE_CHECKING:
    # A submitted step, or its result when it was settled before submitting.
    Task = tuple[Path, Step, Future[StepResult] | StepResult]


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


def _sweep_temporaries(targets):
    """Remove what a killed writer left of ``targets``: the temporary files beside them
    that :func:`palooza.io.atomic.atomic_path` names ``.<stem>.*<suffix>``. Only this
    batch writes the targets, and not now, so none of them is being written. Each folder
    is listed once."""
    folders = {}
    for target in map(Path, targets):
        folders.setdefault(target.parent, []).append(target)
    for folder, group in folders.items():
        try:
            hidden = [entry.name for entry in os.scandir(folder) if entry.name[0] == "."]
        except OSError:
            continue
        for name in hidden:
            if any(name.startswith(f".{t.stem}.") and name.endswith(t.suffix)
                   and len(name) > len(t.stem) + len(t.suffix) + 2 for t in group):
                with contextlib.suppress(OSError):
                    (folder / name).unlink()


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
    _sweep_temporaries(outputs)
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


def settle(plan: Plan, up_to_date: UpToDate) -> dict[tuple[Path, str], StepResult]:
    """The leading steps of each shot that are up to date, found here before anything
    is submitted: ``{(shot, step name): StepResult}``. ``up_to_date(command, argv,
    files)`` is the commands' own check (:func:`palooza.apps.cli.report.up_to_date`) on
    the step's exact command line; one :class:`~palooza.usd.provenance.Files` serves the
    whole plan, so a shot's files are read once. A shot's first step that is not up to
    date and every step after it are left to tasks: once it runs, the later steps read
    a new layer."""
    files = provenance.Files()
    settled: dict[tuple[Path, str], StepResult] = {}
    written: list[Path] = []
    for shot in plan.shots:
        source = shot
        for step in plan.steps:
            start = time.perf_counter()
            argv = plan.argv(shot, step, source)
            if not up_to_date(step.cli, argv[1:], files):
                break
            outputs = plan.outputs_of(shot, step)
            written += outputs
            settled[shot, step.name] = StepResult(
                str(shot), step.name, UP_TO_DATE, seconds=time.perf_counter() - start,
                output=str(outputs[0]), report=_read_report(outputs[-1]), argv=argv)
            if step.writes_layer:
                source = plan.output_of(shot, step)
    _sweep_temporaries(written)
    return settled


def submit(client: Client, plan: Plan, entry: Entry, force: bool = False,
           settled: dict[tuple[Path, str], StepResult] | None = None) -> list[Task]:
    """Submit every (shot, step) of ``plan`` but those ``settled`` (results found before,
    see :func:`settle`); returns ``[(shot, step, future or StepResult)]`` in plan order.
    A step depends on its shot's previous submitted step."""
    settled = settled or {}
    tasks: list[Task] = []
    run_id = uuid.uuid4().hex[:8]  # keys of an earlier run may still name its results
    for shot in plan.shots:
        source, previous = shot, None
        for step in plan.steps:
            if (shot, step.name) in settled:
                tasks.append((shot, step, settled[shot, step.name]))
            else:
                argv = plan.argv(shot, step, source, force)
                previous = client.submit(
                    run_step, entry, str(shot), step.name, argv, plan.outputs_of(shot, step),
                    previous, key=f"{step.name}-{shot.stem}-{len(tasks)}-{run_id}", pure=False)
                tasks.append((shot, step, previous))
            if step.writes_layer:
                source = plan.output_of(shot, step)
    return tasks


def collect(tasks: Sequence[Task]) -> list[StepResult]:
    """Wait for every task, with a progress bar on a terminal; returns the
    :class:`StepResult` of each, in plan order (a result already known is kept). A task
    Dask gave up on (its worker died too often) is an error, and the steps after it are
    blocked."""
    from distributed import as_completed

    futures = [f for _, _, f in tasks if not isinstance(f, StepResult)]
    for _ in progress.bar(as_completed(futures), "batch", min_items=2, total=len(futures)):
        pass
    results: list[StepResult] = []
    failed: dict[Path, str] = {}
    for shot, step, future in tasks:
        if isinstance(future, StepResult):
            results.append(future)
            continue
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


def run_plan(plan: Plan, entry: Entry, up_to_date: UpToDate | None = None,
             client: Client | None = None, scheduler: str | None = None,
             workers: int | None = None, force: bool = False,
             ) -> tuple[list[StepResult], float, int]:
    """Run ``plan``; returns ``(results, seconds, workers)``, workers being how many the
    cluster had, 0 when no step needed one.

    entry: the ``palooza`` entry point the tasks call. up_to_date: the commands' check
    (see :func:`settle`); with it (and without ``force``) the leading up-to-date steps
    of each shot are decided here, and a plan that is up to date everywhere starts or
    contacts no cluster. client: an existing Dask client; else one from :func:`connect`
    (``scheduler``, ``workers``) if any step is to run.
    """
    start = time.perf_counter()
    settled = settle(plan, up_to_date) if up_to_date and not force else {}
    if len(settled) == len(plan.shots) * len(plan.steps):
        results = [settled[shot, step.name] for shot in plan.shots for step in plan.steps]
        return results, time.perf_counter() - start, 0
    with contextlib.ExitStack() as stack:
        if client is None:
            client = stack.enter_context(connect(scheduler, workers))
        count = len(client.scheduler_info(n_workers=-1)["workers"])
        results = collect(submit(client, plan, entry, force, settled))
    return results, time.perf_counter() - start, count
