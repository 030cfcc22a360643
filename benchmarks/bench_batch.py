"""``palooza batch`` at sequence scale: 200 generated shots (the demo's generator with
varied hills and paths, 100-500 frames), each rolled, aimed and put on the ground.

Measures the plan on a LocalCluster of 1 and of 2 worker processes beside a shell loop
of the single commands, the scheduling overhead per task, the speed-up, a re-run with
nothing changed, and the peak memory of one shot's steps. Run with the checkout's
``src`` on PYTHONPATH (the workers inherit it)::

    PYTHONPATH=src python benchmarks/bench_batch.py [--shots 200] [--shell-shots 10]
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from palooza.apps import batch
from palooza.apps.cli import main
from palooza.apps.cli.commands import COMMANDS
from palooza.apps.cli.report import up_to_date
from palooza.apps.demo.scene import Variation, build

# The steps as inline tables, the plan format's compact form.
PLAN = """shots = ["shots/*.usda"]
output = "out/{stem}.{step}.usda"
step = [
  {run = "roll", ball = "/World/Ball"},
  {run = "orient", prim = "/World/Rhino", ball = "/World/Ball", smoothing = 2.0},
  {run = "contact", ground = "/World/Ground", ball = "/World/Ball"},
]
"""


def shell_loop(plan, shots):
    """Each step of each shot as its own ``palooza`` process, one after another, as a
    shell loop would run them; returns (seconds, {(frames, step): peak RSS in MiB})."""
    memory = {}
    start = time.perf_counter()
    for shot in shots:
        source = shot
        frames = Variation.random(int(shot.stem[4:]), (100, 500)).last
        for step in plan.steps:
            argv = plan.argv(shot, step, source, force=True)
            proc = subprocess.Popen([sys.executable, "-m", "palooza", *argv],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            _, status, usage = os.wait4(proc.pid, 0)
            if os.waitstatus_to_exitcode(status) != 0:
                raise SystemExit(f"{argv}: {proc.stderr.read().decode()}")
            memory[frames, step.name] = usage.ru_maxrss / 1024
            source = plan.output_of(shot, step)
    return time.perf_counter() - start, memory


def timed_run(plan, client):
    results, seconds, _ = batch.run_plan(plan, main, up_to_date, client=client)
    bad = [r for r in results if r.status not in ("ok", "up-to-date")]
    if bad:
        raise SystemExit(f"{len(bad)} steps failed, e.g. {bad[0].shot}: {bad[0].error}")
    return results, seconds


def noop(i):
    return i


def overhead_of_empty_tasks(client, n=2000):
    """Seconds per task of the scheduler alone: ``n`` tasks that do nothing."""
    start = time.perf_counter()
    client.gather(client.map(noop, range(n), pure=False))
    return (time.perf_counter() - start) / n


def main_bench():
    parser = argparse.ArgumentParser()
    parser.add_argument("--shots", type=int, default=200)
    parser.add_argument("--shell-shots", type=int, default=10,
                        help="shots the shell loop runs (its time is scaled to all shots)")
    parser.add_argument("--keep", type=Path, default=None, help="folder to keep the run in")
    args = parser.parse_args()
    folder = Path(args.keep or tempfile.mkdtemp(prefix="palooza-bench-batch-"))
    (folder / "shots").mkdir(parents=True, exist_ok=True)
    for i in range(args.shots):
        build(folder / "shots" / f"shot{i:03d}.usda", Variation.random(i, (100, 500)))
    (folder / "plan.toml").write_text(PLAN)
    plan = batch.load_plan(folder / "plan.toml", COMMANDS)
    frames = [Variation.random(i, (100, 500)).last for i in range(args.shots)]
    tasks = args.shots * len(plan.steps)
    print(f"{args.shots} shots ({min(frames)}-{max(frames)} frames, {sum(frames)} in all), "
          f"{tasks} tasks, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")

    subset = sorted(plan.shots)[:args.shell_shots]
    shell_s, memory = shell_loop(plan, subset)
    shell_all = shell_s * args.shots / len(subset)
    shutil.rmtree(folder / "out")

    rows = {}
    for workers in (1, 2):
        start = time.perf_counter()
        with batch.connect(workers=workers) as client:
            started = time.perf_counter() - start
            results, seconds = timed_run(plan, client)
            work = sum(r.seconds for r in results)
            empty = overhead_of_empty_tasks(client)
            rerun_s = None
            if workers == 2:
                again, rerun_s = timed_run(plan, client)
                assert {r.status for r in again} == {"up-to-date"}
        rows[workers] = (started, seconds, work, empty, rerun_s)
        if workers == 1:
            shutil.rmtree(folder / "out")
        print(f"{workers} workers: start {started:.1f} s, run {seconds:.1f} s, "
              f"work in tasks {work:.1f} s, load {os.getloadavg()[0]:.1f}", flush=True)

    t1, t2 = rows[1][1], rows[2][1]
    per_task_1 = (t1 - rows[1][2]) / tasks
    per_task_2 = (2 * t2 - rows[2][2]) / tasks
    print()
    print("| measure | result | target |")
    print("| --- | --- | --- |")
    print(f"| shell loop of single commands, {args.shots} shots (measured on "
          f"{len(subset)}, scaled) | {shell_all:.0f} s ({shell_s / (3 * len(subset)):.2f} s a "
          f"command) | |")
    print(f"| batch, 1 worker (cluster start {rows[1][0]:.1f} s not included) | {t1:.0f} s "
          f"({shell_all / t1:.1f}x the shell loop) | |")
    print(f"| batch, 2 workers (cluster start {rows[2][0]:.1f} s not included) | {t2:.0f} s "
          f"({shell_all / t2:.1f}x the shell loop) | |")
    print(f"| speed-up, 2 workers over 1 | {t1 / t2:.2f} | >= {0.8 * 2:.1f} (0.8 x 2 cores) |")
    print(f"| scheduling overhead per task, 1 worker: wall minus time in the command, "
          f"per task | {1000 * per_task_1:.0f} ms | <= 50 ms |")
    print(f"| same, 2 workers (2 x wall minus time in commands, per task) | "
          f"{1000 * per_task_2:.0f} ms | <= 50 ms |")
    print(f"| Dask alone: empty tasks, 1 / 2 workers | {1000 * rows[1][3]:.1f} ms / "
          f"{1000 * rows[2][3]:.1f} ms | |")
    print(f"| re-run with nothing changed, 2 workers | {rows[2][4]:.1f} s "
          f"({100 * rows[2][4] / t2:.1f}% of the first run) | <= 5% |")
    print()
    print("| peak memory of one command (MiB) | " +
          " | ".join(s.name for s in plan.steps) + " |")
    print("| --- |" + " --- |" * len(plan.steps))
    for n in sorted({f for f, _ in memory}):
        print(f"| {n} frames | " +
              " | ".join(f"{memory[n, s.name]:.0f}" for s in plan.steps) + " |")
    if args.keep is None:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main_bench()
