"""``--frames``, ``--report``, ``--fail-above`` and ``--skip-unchanged`` on every command,
run through the real command line on real USD shots."""

import json
import urllib.request

import numpy as np
import pytest
from matplotlib.image import imread
from pxr import Sdf, Usd, UsdGeom
from test_dent_cli import animated_shot, plane_trough, shot_result

from palooza.apps.cli import main
from palooza.apps.cli.report import up_to_date
from palooza.apps.demo.scene import Variation, build
from palooza.usd import provenance

FRAMES = "10-20"


def palooza(*args):
    """Run the command line in this process; returns the exit status."""
    try:
        main([str(a) for a in args])
    except SystemExit as exc:
        return exc.code
    return 0


@pytest.fixture(scope="module")
def shot(tmp_path_factory):
    """A 30-frame demo-like shot: ball, character, ground."""
    return build(tmp_path_factory.mktemp("shot") / "shot.usda", Variation.random(3, (30, 30)))


@pytest.fixture(scope="module")
def dent_shot(tmp_path_factory):
    path = tmp_path_factory.mktemp("dent") / "body.usda"
    animated_shot(path, plane_trough(scale=0.3), 4)
    return path


# Each layer-writing command with the options of a small run on the shot fixture.
COMMANDS = {
    "roll": ["--ball", "/World/Ball"],
    "roll-ground": ["--ball", "/World/Ball", "--ground", "/World/Ground"],
    "orient": ["--prim", "/World/Rhino", "--ball", "/World/Ball", "--smoothing", "2"],
    "rig": ["--ball", "/World/Ball", "--character", "/World/Rhino",
            "--guide", "/World/Rhino/LeftFoot", "--roll", "/World/Rhino/LeftFoot=12-16"],
    "cycle": ["--prim", "/World/Ball", "--stride", "1", "--cycle-length", "8"],
    "retime": ["--prim", "/World/Ball", "--stride", "1", "--cycle-length", "8"],
    "contact": ["--ground", "/World/Ground", "--ball", "/World/Ball"],
}


def run_command(name, shot, out, *extra):
    command = name.split("-")[0]
    return palooza(command, shot, *COMMANDS[name], "-o", out, *extra)


def samples(path):
    """{attribute path: {time: value}} of every time sample authored in the layer."""
    layer = Sdf.Layer.OpenAsAnonymous(str(path))
    found = {}

    def visit(p):
        if p.IsPropertyPath():
            times = layer.ListTimeSamplesForPath(p)
            if times:
                found[str(p)] = {t: layer.QueryTimeSample(p, t) for t in times}

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return found


@pytest.mark.parametrize("name", list(COMMANDS))
def test_a_frame_range_writes_the_full_runs_samples_on_those_frames_only(tmp_path, shot, name):
    assert run_command(name, shot, tmp_path / "full.usda") == 0
    assert run_command(name, shot, tmp_path / "range.usda", "--frames", FRAMES) == 0
    full, part = samples(tmp_path / "full.usda"), samples(tmp_path / "range.usda")
    assert part and set(part) == set(full)
    for attr, values in part.items():
        assert sorted(values) == [float(t) for t in range(10, 21)], attr
        assert values == {t: full[attr][t] for t in values}, attr


def test_a_step_writes_every_other_frame_and_a_subframe_step_writes_between_frames(
        tmp_path, shot):
    assert run_command("roll", shot, tmp_path / "every2.usda", "--frames", "10-20x2") == 0
    assert run_command("roll", shot, tmp_path / "half.usda", "--frames", "10-12x0.5") == 0
    for values in samples(tmp_path / "every2.usda").values():
        assert sorted(values) == [10.0, 12.0, 14.0, 16.0, 18.0, 20.0]
    for values in samples(tmp_path / "half.usda").values():
        assert sorted(values) == [10.0, 10.5, 11.0, 11.5, 12.0]


def test_dent_pulls_and_writes_only_the_samples_in_the_range(tmp_path, dent_shot):
    out, part = tmp_path / "full.usda", tmp_path / "range.usda"
    args = ["--region", "primvars:palooza:dentMask"]
    assert palooza("dent", dent_shot, "-o", out, *args) == 0
    assert palooza("dent", dent_shot, "-o", part, *args, "--frames", "2-3") == 0
    full, = samples(out).values()
    ranged, = samples(part).values()
    assert sorted(ranged) == [2.0, 3.0]
    assert all(np.array_equal(ranged[t], full[t]) for t in ranged)


@pytest.mark.parametrize("text, message", [
    ("20-10", "end before start"), ("ten", "expected A-B"), ("1-500", "reach outside"),
    ("5-9x0", "step must be positive")])
def test_a_bad_frame_range_is_a_one_line_error_and_writes_nothing(tmp_path, shot, capsys,
                                                                   text, message):
    assert run_command("roll", shot, tmp_path / "out.usda", "--frames", text) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not (tmp_path / "out.usda").exists()


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_reports_what_it_read_wrote_and_measured(tmp_path, shot, name):
    out, report = tmp_path / "out.usda", tmp_path / "report.json"
    assert run_command(name, shot, out, "--report", report) == 0
    doc = json.loads(report.read_text())
    assert doc["schema"] == "palooza.report/1" and doc["status"] == "ok"
    assert doc["command"] == name.split("-")[0]
    assert doc["read"] == [str(shot.resolve())] and doc["written"] == [str(out)]
    stamp = Sdf.Layer.OpenAsAnonymous(str(out)).customLayerData["palooza"]
    assert stamp["hash"] == doc["hash"] and stamp["command"] == doc["command"]
    assert doc["timings"]["total_s"] > 0
    assert doc["figures"], "no figures"


def test_contact_reports_per_frame_gaps_and_fails_above_a_threshold(tmp_path, shot, capsys):
    out, report = tmp_path / "out.usda", tmp_path / "report.json"
    assert run_command("contact", shot, out, "--report", report, "--fail-above", "1e-6") == 3
    doc = json.loads(report.read_text())
    assert doc["status"] == "failed-check" and out.exists()
    gaps = next(s for s in doc["per_frame"] if s["name"] == "/World/Ball gap")
    assert len(gaps["frames"]) == len(gaps["values"]) == 30
    assert doc["figures"]["checked"]["value"] > 1e-6
    assert "exceeds --fail-above" in capsys.readouterr().err
    assert run_command("contact", shot, out, "--report", report, "--fail-above", "10") == 0
    assert json.loads(report.read_text())["status"] == "ok"


def test_float_report_measures_each_frame_of_a_range_and_fails_above_a_threshold(tmp_path,
                                                                                 shot):
    report, png = tmp_path / "floats.json", tmp_path / "floats.png"
    args = ["float-report", shot, "--ground", "/World/Ground", "--frames", "1-3",
            "--density", "1", "--report", report, "--png", png]
    assert palooza(*args, "--fail-above", "10") == 0
    doc = json.loads(report.read_text())
    highest = next(s for s in doc["per_frame"] if s["name"] == "largest height")
    assert highest["frames"] == [1.0, 2.0, 3.0] and doc["written"] == [str(png)]
    assert palooza(*args, "--fail-above", "1e-9") == 3
    assert json.loads(report.read_text())["status"] == "failed-check"


def test_dent_and_demo_report_their_files(tmp_path, dent_shot):
    report = tmp_path / "dent.json"
    assert palooza("dent", dent_shot, "-o", tmp_path / "out.usda", "--region",
                   "primvars:palooza:dentMask", "--report", report) == 0
    assert json.loads(report.read_text())["figures"]["frames"] == 4
    assert palooza("demo", "--out", tmp_path / "demo", "--report", tmp_path / "demo.json") == 0
    written = json.loads((tmp_path / "demo.json").read_text())["written"]
    assert str(tmp_path / "demo" / "walking.usda") in written


def test_skip_unchanged_leaves_an_up_to_date_output_and_reruns_a_changed_one(tmp_path, shot,
                                                                            capsys):
    src = tmp_path / "shot.usda"
    src.write_bytes(shot.read_bytes())
    out = tmp_path / "out.usda"
    assert run_command("roll", src, out, "--skip-unchanged") == 0
    before = out.stat().st_mtime_ns
    capsys.readouterr()
    assert run_command("roll", src, out, "--skip-unchanged") == 0
    assert "up to date" in capsys.readouterr().out and out.stat().st_mtime_ns == before
    assert run_command("roll", src, out, "--skip-unchanged", "--frames", "5-9") == 0
    assert "up to date" not in capsys.readouterr().out
    build(src, Variation.random(4, (30, 30)))
    assert run_command("roll", src, out, "--skip-unchanged", "--frames", "5-9") == 0
    assert "up to date" not in capsys.readouterr().out


class Asked(provenance.Files):
    """Input files for hashes that note each file asked about."""

    def __init__(self):
        super().__init__()
        self.asked = []

    def digest(self, path):
        self.asked.append(path)
        return super().digest(path)

    def assets(self, path):
        self.asked.append(path)
        return super().assets(path)


def test_the_up_to_date_check_decides_a_missing_output_without_reading_the_shot(tmp_path,
                                                                                shot):
    # A batch's first run asks this of every shot before anything is submitted.
    from palooza.apps.cli.commands import roll_command

    out = tmp_path / "out.usda"
    argv = [str(shot), *COMMANDS["roll"], "--output", str(out), "--skip-unchanged"]
    files = Asked()
    assert not up_to_date(roll_command, argv, files) and files.asked == []
    assert palooza("roll", *argv) == 0
    assert not up_to_date(roll_command, argv[:-1], files) and files.asked == []
    # With the output there, the shot is read and hashed to compare with its record.
    assert up_to_date(roll_command, argv, files) and files.asked


def test_the_recorded_hash_reads_the_same_from_a_layer_header_as_through_sdf(tmp_path, shot):
    out = tmp_path / "out.usda"
    assert run_command("roll", shot, out, "--report", tmp_path / "r.json") == 0
    made = json.loads((tmp_path / "r.json").read_text())["hash"]
    assert provenance.recorded_hash(out) == made
    # Layers that do not start with palooza's record are read by Sdf: another key first,
    # a binary layer; and an edited record is what the header says.
    layer = Sdf.Layer.OpenAsAnonymous(str(out))
    layer.customLayerData = {**layer.customLayerData, "aardvark": "first"}
    layer.Export(str(tmp_path / "other.usda"))
    layer.Export(str(tmp_path / "binary.usdc"))
    for other in ("other.usda", "binary.usdc"):
        assert provenance.recorded_hash(tmp_path / other) == made, other
    forged = "0" * 64
    out.write_text(out.read_text().replace(made, forged))
    assert provenance.recorded_hash(out) == forged
    assert provenance.recorded_hash(tmp_path / "missing.usda") is None


def test_view_reports_the_scene_and_address_once_serving_and_again_when_stopped(tmp_path,
                                                                               shot):
    from viewer_support import BUNDLE, viewing

    if not BUNDLE.exists():
        pytest.skip("the viewer bundle is not built: run `make viewer`")
    report = tmp_path / "view.json"
    with viewing(shot, "--report", report) as (proc, line):
        serving = json.loads(report.read_text())  # written before the address is printed
        served = serving["figures"]["served"]
        assert served["serving"] is True and served["url"] in line
        with urllib.request.urlopen(served["url"] + "scene/scene.json", timeout=30) as r:
            assert json.loads(r.read())["ground"]["path"] == "/World/Ground"
    assert proc.returncode == 0, proc.output
    doc = json.loads(report.read_text())
    assert doc["schema"] == "palooza.report/1" and doc["command"] == "view"
    assert doc["status"] == "ok" and doc["read"] == [str(shot)] and doc["written"] == []
    assert doc["figures"]["served"] == {**served, "serving": False}
    scene = doc["figures"]["scene"]
    assert scene["shot"] == str(shot) and scene["frames"] == 30
    assert scene["bytes"]["scene.bin"] > 0
    assert 0 < doc["timings"]["export_s"] < doc["timings"]["total_s"]
    assert doc["warnings"] == []


def test_view_of_a_missing_shot_reports_the_error(tmp_path):
    report = tmp_path / "view.json"
    assert palooza("view", tmp_path / "no.usda", "--no-browser", "--report", report) == 2
    doc = json.loads(report.read_text())
    assert doc["status"] == "error" and "no such file" in doc["error"]
    assert "served" not in doc["figures"]


def test_dent_reports_how_far_the_region_moved_on_each_frame(tmp_path, dent_shot):
    out, report = tmp_path / "out.usda", tmp_path / "dent.json"
    assert palooza("dent", dent_shot, "-o", out, "--region", "primvars:palooza:dentMask",
                   "--report", report) == 0
    doc = json.loads(report.read_text())
    series = {s["name"]: s for s in doc["per_frame"]}
    largest, rms = series["region largest motion"], series["region RMS motion"]
    assert largest["frames"] == rms["frames"] == [1.0, 2.0, 3.0, 4.0]
    assert largest["unit"] == "stage units"
    # Measured here from the files: only the region moves, so the largest distance over
    # every vertex is the region's; its RMS lies between that over the whole mask (which
    # counts the fixed border vertices) and the largest.
    before, after = shot_result(dent_shot, 4), shot_result(out, 4)
    stage = Usd.Stage.Open(str(dent_shot))
    mask = np.asarray(UsdGeom.PrimvarsAPI(stage.GetPrimAtPath("/World/body"))
                      .GetPrimvar("palooza:dentMask").Get()) > 0
    for i, (b, a) in enumerate(zip(before, after, strict=True)):
        moved = np.linalg.norm(a - b, axis=1)
        assert largest["values"][i] == pytest.approx(moved.max(), rel=1e-4, abs=1e-6)
        assert np.sqrt(np.mean(moved[mask] ** 2)) * (1 - 1e-4) <= rms["values"][i] \
            <= largest["values"][i]
    # The fixture's dent deepens frame by frame, and so does the pull.
    assert np.all(np.diff(largest["values"]) > 0)
    motion = doc["figures"]["motion"]
    assert motion["largest"] == max(largest["values"]) and motion["largest_frame"] == 4.0
    assert palooza("dent", dent_shot, "-o", out, "--region", "primvars:palooza:dentMask",
                   "--frames", "2-3", "--report", report) == 0
    part = {s["name"]: s for s in json.loads(report.read_text())["per_frame"]}
    assert part["region largest motion"]["frames"] == [2.0, 3.0]
    assert part["region largest motion"]["values"] == pytest.approx(largest["values"][1:3])


def test_render_reports_the_sheet_each_frame_written_and_the_gaps_it_drew(tmp_path, shot):
    sheet, folder, report = tmp_path / "sheet.png", tmp_path / "frames", tmp_path / "r.json"
    assert palooza("render", shot, "--frames", "1-9x4", "--frame-dir", folder, "-o", sheet,
                   "--report", report) == 0
    doc = json.loads(report.read_text())
    assert doc["schema"] == "palooza.report/1" and doc["command"] == "render"
    assert doc["status"] == "ok" and doc["read"] == [str(shot.resolve())]
    assert doc["outputs"] == {"output": str(sheet), "frame_dir": str(folder)}
    # What was written is what is on disk: the sheet, then one PNG per frame drawn.
    frames = sorted(folder.iterdir())
    assert [p.name for p in frames] == ["shot.0001.png", "shot.0005.png", "shot.0009.png"]
    assert doc["written"] == [str(sheet), *map(str, frames)]
    assert all(imread(p).shape[:2] == (300, 400) for p in frames)
    assert imread(sheet).shape[1] >= 3 * 400
    figures = doc["figures"]
    assert figures["frames_drawn"] == 3 and figures["frame_range"] == [1, 9]
    assert figures["camera"] == "/World/TrackingCamera"   # the shot's first camera
    # The ball's gap is that of contact's report (before correction) on the same frames.
    contact = tmp_path / "contact.json"
    assert palooza("contact", shot, "--ground", "/World/Ground", "--ball", "/World/Ball",
                   "--frames", "1-9x4", "-o", tmp_path / "c.usda", "--report", contact) == 0
    expected = next(s for s in json.loads(contact.read_text())["per_frame"]
                    if s["name"] == "/World/Ball gap")
    gaps = {s["name"]: s for s in doc["per_frame"]}
    ball = gaps["Ball gap"]
    assert ball["frames"] == expected["frames"] == [1.0, 5.0, 9.0]
    np.testing.assert_allclose(ball["values"], expected["values"], atol=1e-6)
    worst = int(np.argmax(np.abs(ball["values"])))
    assert figures["largest_gap"]["Ball"] == {"gap": ball["values"][worst],
                                              "frame": ball["frames"][worst]}
    assert doc["warnings"] == [] and doc["timings"]["total_s"] > 0


def test_every_command_of_the_command_line_takes_a_report():
    # Walks what `palooza --help` lists, so a command added later cannot miss --report;
    # batch's is its combined report, in a schema of its own.
    from palooza.apps.cli import _register, cli

    _register()
    assert len(cli.commands) >= 12
    for name, command in cli.commands.items():
        option = next((p for p in command.params if "--report" in getattr(p, "opts", ())),
                      None)
        assert option is not None, f"palooza {name} has no --report"
        assert "schema palooza." in option.help, name
