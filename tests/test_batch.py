"""``palooza batch`` on a real Dask LocalCluster over real USD shots: the same bytes as the
commands, isolated failures, a killed worker, re-runs that skip, and bad plans."""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from conftest import run_cli
from pxr import Gf, Sdf

import palooza
from palooza.apps import batch
from palooza.apps.cli import main
from palooza.apps.cli.commands import COMMANDS
from palooza.apps.cli.report import up_to_date
from palooza.apps.demo.scene import Variation, ball_keys, build
from palooza.errors import PaloozaError

distributed = pytest.importorskip("distributed")

STEPS = """
[[step]]
run = "roll"
ball = "/World/Ball"

[[step]]
run = "orient"
prim = "/World/Rhino"
ball = "/World/Ball"
smoothing = 1.5

[[step]]
run = "contact"
ground = "/World/Ground"
ball = "/World/Ball"
"""


@pytest.fixture(scope="module")
def client():
    """Two worker processes, one thread each, as ``palooza batch`` starts them."""
    with batch.connect(workers=2) as c:
        yield c


@pytest.fixture
def farm(tmp_path):
    """A client of a cluster in processes of its own, as a farm's is: ``dask scheduler``
    and ``dask worker`` (two processes, one thread each) met through a scheduler file.
    (A LocalCluster's scheduler runs in this process, where a shipped package would
    replace the palooza the other tests import.)"""
    dask = str(Path(sys.executable).with_name("dask"))
    file = str(tmp_path / "scheduler.json")
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    processes = [subprocess.Popen([dask, "scheduler", "--scheduler-file", file, "--port", "0",
                                   "--no-dashboard"], **quiet)]
    try:
        deadline = time.monotonic() + 60
        while not os.path.exists(file) and time.monotonic() < deadline:
            time.sleep(0.1)
        processes.append(subprocess.Popen([dask, "worker", "--scheduler-file", file,
                                           "--nworkers", "2", "--nthreads", "1",
                                           "--no-dashboard"], **quiet))
        with distributed.Client(scheduler_file=file) as c:
            c.wait_for_workers(2, timeout=60)
            yield c
    finally:
        for process in processes[::-1]:
            process.terminate()
            process.wait(timeout=30)


def write_plan(folder, steps=STEPS, shots='["shots/*.usda"]',
               output='"out/{stem}.{step}.usda"'):
    plan = Path(folder) / "plan.toml"
    plan.write_text(f"shots = {shots}\noutput = {output}\n{textwrap.dedent(steps)}")
    return plan


def write_shots(folder, n=3, frames=(20, 30)):
    (Path(folder) / "shots").mkdir(parents=True, exist_ok=True)
    return [build(Path(folder) / "shots" / f"s{i}.usda", Variation.random(i, frames))
            for i in range(n)]


def run(plan_path, client, force=False):
    """Run the plan; returns {(shot stem, step): StepResult}."""
    plan = batch.load_plan(plan_path, COMMANDS)
    results, _, _ = batch.run_plan(plan, main, up_to_date, client=client, force=force)
    return {(Path(r.shot).stem, r.step): r for r in results}


def outputs(folder):
    return {p.name: p.read_bytes() for p in sorted((Path(folder) / "out").glob("*.usda"))}


def test_workers_run_this_checkout_of_palooza(client):
    files = client.run(lambda: __import__("palooza").__file__)
    assert set(files.values()) == {palooza.__file__}


def test_a_plan_writes_the_same_bytes_as_the_commands_one_by_one(tmp_path, client):
    shots = write_shots(tmp_path, n=2)
    results = run(write_plan(tmp_path), client)
    assert {r.status for r in results.values()} == {"ok"} and len(results) == 6
    by_hand = tmp_path / "by_hand"
    (by_hand / "out").mkdir(parents=True)
    shutil.copytree(tmp_path / "shots", by_hand / "shots")
    stem = shots[0].stem
    src = by_hand / "shots" / shots[0].name
    for step, options in (("roll", ["--ball", "/World/Ball"]),
                          ("orient", ["--prim", "/World/Rhino", "--ball", "/World/Ball",
                                      "--smoothing", "1.5"]),
                          ("contact", ["--ground", "/World/Ground", "--ball", "/World/Ball"])):
        out = by_hand / "out" / f"{stem}.{step}.usda"
        assert run_cli(step, src, *options, "-o", out).returncode == 0
        src = out
    made = outputs(tmp_path)
    assert len(made) == 6
    for name, data in outputs(by_hand).items():
        assert made[name] == data, name


def test_a_rerun_skips_everything_and_a_changed_shot_reruns_only_its_own_steps(tmp_path,
                                                                                client):
    shots = write_shots(tmp_path)
    plan = write_plan(tmp_path)
    run(plan, client)
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "out").glob("*.usda")}
    assert {r.status for r in run(plan, client).values()} == {"up-to-date"}
    assert {p: p.stat().st_mtime_ns for p in before} == before
    changed = Variation.random(10, (20, 30))
    build(shots[1], changed)
    again = run(plan, client)
    for (stem, step), r in again.items():
        assert r.status == ("ok" if stem == "s1" else "up-to-date"), (stem, step)
    rolled = Sdf.Layer.OpenAsAnonymous(str(tmp_path / "out" / "s1.roll.usda"))
    first = rolled.QueryTimeSample("/World/Ball.xformOp:translate:palooza", 1.0)
    assert list(first) == pytest.approx(ball_keys(variation=changed)[1][0])


def test_a_changed_step_option_reruns_that_step_and_the_steps_after_it(tmp_path, client):
    write_shots(tmp_path, n=1)
    run(write_plan(tmp_path), client)
    again = run(write_plan(tmp_path, STEPS.replace("smoothing = 1.5", "smoothing = 3")),
                client)
    assert [again["s0", s].status for s in ("roll", "orient", "contact")] == \
        ["up-to-date", "ok", "ok"]
    # The leading up-to-date step is found before submitting; the others ran in workers.
    assert again["s0", "roll"].worker is None
    assert again["s0", "orient"].worker and again["s0", "contact"].worker


def test_an_unchanged_plan_is_found_up_to_date_without_starting_or_reaching_a_cluster(
        tmp_path, client):
    write_shots(tmp_path, n=2)
    plan = write_plan(tmp_path)
    run(plan, client)
    # Nothing listens on port 9: a batch that tried to reach the scheduler would fail.
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"}
    proc = subprocess.run([sys.executable, "-m", "palooza", "batch", str(plan),
                           "--scheduler", "tcp://127.0.0.1:9"],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "6 up-to-date in" in proc.stdout and "with no cluster started" in proc.stdout
    doc = json.loads((tmp_path / "batch-report.json").read_text())
    assert doc["workers"] == 0 and doc["steps"] == {"up-to-date": 6}
    contact = doc["shots"][0]["steps"][2]
    assert contact["status"] == "up-to-date" and contact["worker"] is None
    assert contact["figures"]["/World/Ball"]["frames"] > 0  # the figures of the run that made it


def test_a_changed_intermediate_layer_reruns_only_the_steps_that_read_it(tmp_path, client):
    write_shots(tmp_path, n=2)
    plan = write_plan(tmp_path)
    run(plan, client)
    oriented = tmp_path / "out" / "s0.orient.usda"
    layer = Sdf.Layer.FindOrOpen(str(oriented))
    spec = layer.GetAttributeAtPath("/World/Rhino.xformOp:orient:palooza")
    frame = layer.ListTimeSamplesForPath(spec.path)[3]
    layer.SetTimeSample(spec.path, frame, Gf.Quatf(1, 0, 0, 0))
    layer.Save()
    again = run(plan, client)
    assert {k: r.status for k, r in again.items() if r.status != "up-to-date"} == \
        {("s0", "contact"): "ok"}
    assert again["s0", "orient"].worker is None and again["s0", "contact"].worker
    # What the batch wrote is what the command writes from the edited layer.
    made = (tmp_path / "out" / "s0.contact.usda").read_bytes()
    argv = [a for a in again["s0", "contact"].argv if a != "--skip-unchanged"]
    assert run_cli(*argv).returncode == 0
    assert (tmp_path / "out" / "s0.contact.usda").read_bytes() == made


def float_report_plan(folder, option):
    """One shot and one float-report step with the extra ``option`` line."""
    write_shots(folder, n=1)
    steps = f'[[step]]\nrun = "float-report"\nground = "/World/Ground"\n{option}\n'
    return batch.load_plan(write_plan(folder, steps), COMMANDS)


def test_float_report_pictures_are_in_the_html_report(tmp_path, client):
    plan = float_report_plan(tmp_path, "density = 1")
    results, seconds, _ = batch.run_plan(plan, main, up_to_date, client=client)
    _, page = batch.write_report(plan, results, seconds, 2)
    assert (tmp_path / "out" / "s0.float-report.png").is_file()
    assert 'src="out/s0.float-report.png"' in page.read_text()


def test_a_worker_killed_mid_task_is_retried_and_leaves_no_partial_file(tmp_path, client):
    plan = float_report_plan(tmp_path, 'frames = "1-10"')
    killed = []

    def kill_the_first_busy_worker():
        deadline = time.monotonic() + 60
        while not killed and time.monotonic() < deadline:
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                time.sleep(0.5)  # inside the step, which takes seconds
                pid = client.run(os.getpid, workers=busy[:1])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
            time.sleep(0.05)

    killer = threading.Thread(target=kill_the_first_busy_worker)
    killer.start()
    results, _, _ = batch.run_plan(plan, main, up_to_date, client=client)
    killer.join()
    assert killed, "no worker was busy"
    assert [r.status for r in results] == ["ok"]
    assert not results[0].worker.endswith(f":{killed[0]}")
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir()) == ["s0.float-report.json",
                                                     "s0.float-report.png"]
    for report in out.glob("*.json"):
        assert json.loads(report.read_text())["status"] == "ok"


BAD_PLANS = {
    "unknown step": ('[[step]]\nrun = "rol"\n', 5, "unknown command 'rol'"),
    "unknown option": ('[[step]]\nrun = "roll"\nball = "/World/Ball"\nbal = "x"\n', 7,
                       "roll has no option 'bal'"),
    "bad option value": ('[[step]]\nrun = "roll"\nball = "/W/B"\nradius = "big"\n', 7,
                         "must be a positive number (got 'big')"),
    "missing option": ('[[step]]\nrun = "orient"\nball = "/W/B"\n', 4, "--prim"),
    "bad frame range": ('[[step]]\nrun = "roll"\nball = "/W/B"\nframes = "9-1"\n', 4,
                        "end before start"),
    "option set by the batch": ('[[step]]\nrun = "roll"\nreport = "x.json"\n', 6,
                                "set by the batch"),
    "the viewer, which serves until stopped": ('[[step]]\nrun = "view"\n', 5,
                                               "unknown command 'view'"),
}


@pytest.mark.parametrize("case", list(BAD_PLANS))
def test_a_bad_plan_is_a_one_line_error_naming_its_line(tmp_path, case):
    steps, line, message = BAD_PLANS[case]
    write_shots(tmp_path, n=1, frames=(20, 20))
    plan = write_plan(tmp_path, "\n" + steps)
    with pytest.raises(PaloozaError) as info:
        batch.load_plan(plan, COMMANDS)
    text = str(info.value)
    assert text.startswith(f"{plan}:{line}: ") and message in text and "\n" not in text


def test_a_plan_naming_a_missing_shot_or_broken_toml_is_a_one_line_error(tmp_path):
    plan = write_plan(tmp_path, STEPS, shots='["shots/nothing-*.usda"]')
    with pytest.raises(PaloozaError, match=rf"^{plan}:1: 'shots/nothing-\*.usda': matches no"):
        batch.load_plan(plan, COMMANDS)
    plan.write_text('shots = ["a.usda"]\noutput = out/{stem}.usda\n')
    with pytest.raises(PaloozaError, match=rf"^{plan}:2: not a TOML plan: Invalid value$"):
        batch.load_plan(plan, COMMANDS)


def test_steps_written_as_inline_tables_are_the_same_steps(tmp_path):
    write_shots(tmp_path, n=1, frames=(20, 20))
    tables = batch.load_plan(write_plan(tmp_path), COMMANDS).steps
    inline = batch.load_plan(write_plan(tmp_path, """step = [
        {run = "roll", ball = "/World/Ball"},
        {run = "orient", prim = "/World/Rhino", ball = "/World/Ball", smoothing = 1.5},
        {run = "contact", ground = "/World/Ground", ball = "/World/Ball"}]
        """), COMMANDS).steps
    assert [(s.name, s.options) for s in inline] == [(s.name, s.options) for s in tables]


def test_outputs_beside_the_shots_are_not_taken_for_shots_on_the_next_run(tmp_path):
    shots = write_shots(tmp_path, n=2, frames=(20, 20))
    (tmp_path / "shots" / "s0.roll.usda").write_bytes(shots[0].read_bytes())
    plan = batch.load_plan(write_plan(tmp_path, output='"{dir}/{stem}.{step}.usda"'),
                           COMMANDS)
    assert plan.shots == [s.resolve() for s in shots]


def test_the_batch_command_line_refuses_a_bad_plan_with_status_2(tmp_path):
    plan = write_plan(tmp_path, '[[step]]\nrun = "fly"\n', shots='["*.usda"]')
    build(tmp_path / "a.usda", Variation(last=20))
    proc = run_cli("batch", plan)
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith("error:") and "unknown command 'fly'" in proc.stderr


def test_on_a_running_cluster_a_failing_shot_is_isolated_and_the_batch_exits_non_zero(
        tmp_path, farm):
    write_shots(tmp_path, n=2, frames=(20, 20))
    (tmp_path / "shots" / "broken.usda").write_text("#usda 1.0\n(\n upAxis = \"Y\"\n)\n")
    plan = write_plan(tmp_path, STEPS.split("[[step]]\nrun = \"contact\"")[0])
    proc = run_cli("batch", plan, "--scheduler", farm.scheduler.address)
    assert proc.returncode == 1
    assert "broken.usda roll: error: no prim at /World/Ball" in proc.stdout
    assert "1 of 3 shots failed: broken.usda" in proc.stderr
    doc = json.loads((tmp_path / "batch-report.json").read_text())
    status = {Path(s["shot"]).name: [t["status"] for t in s["steps"]] for s in doc["shots"]}
    assert status == {"broken.usda": ["error", "blocked"], "s0.usda": ["ok", "ok"],
                      "s1.usda": ["ok", "ok"]}
    page = (tmp_path / "batch-report.html").read_text()
    assert "broken.usda" in page and "no prim at /World/Ball" in page
    shipped = farm.run(lambda: __import__("palooza").__file__)
    assert all(".zip" in f for f in shipped.values()), shipped


if sys.platform == "win32":  # pragma: no cover
    pytest.skip("worker processes are killed with POSIX signals", allow_module_level=True)
