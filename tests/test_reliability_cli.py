"""Issue 15's reproductions: every command fails with one line and exit 2 (usage errors
add click's help hint), never destroys an input, never writes a non-finite value, never
runs past its memory budget, and prints user text as it is."""

import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import error_line, write_ball_shot
from pxr import Gf, Sdf, Usd, UsdGeom

from palooza.apps.cli import main
from palooza.apps.demo import scene as demo


def run(*argv):
    """Run the command line in this process; returns the exit status."""
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in argv])
    return done.value.code


def fails_cleanly(capsys, *argv, message=""):
    """The command exits 2 with one error line containing ``message``; returns the line."""
    status = run(*argv)
    err = capsys.readouterr().err
    assert status == 2, err
    line = error_line(err)
    assert message in line, line
    return line


def listing(folder):
    return sorted(p.name for p in Path(folder).iterdir())


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    """The demo's files (shot, rolled, walk cycle, ...), written once for the module."""
    out = tmp_path_factory.mktemp("demo")
    assert run("demo", "--out", out) == 0
    return out


@pytest.fixture
def shots(demo_dir, tmp_path):
    """A private copy of the demo's files."""
    for p in demo_dir.iterdir():
        shutil.copy(p, tmp_path / p.name)
    return tmp_path


def edited_demo(path, edit):
    """The demo shot at ``path`` with ``edit(stage)`` applied."""
    demo.build(path)
    stage = Usd.Stage.Open(str(path))
    edit(stage)
    stage.GetRootLayer().Save()
    return path


# 1. OS and USD write errors


def test_an_unwritable_folder_is_one_line_and_exit_2(ball_shot, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    cmd = ["setpriv", "--bounding-set=-dac_override,-dac_read_search", sys.executable, "-m",
           "palooza", "roll", ball_shot, "--ball", "/World/Ball", "-o", locked / "r.usda"]
    if shutil.which("setpriv") is None and os.geteuid() == 0:
        pytest.skip("needs setpriv to drop root's override of permissions")
    if os.geteuid() != 0:
        cmd = cmd[2:]
    result = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert "cannot write in" in error_line(result.stderr)
    assert listing(locked) == []


def test_an_output_under_a_file_is_one_line_and_exit_2(ball_shot, tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    fails_cleanly(capsys, "roll", ball_shot, "--ball", "/World/Ball", "-o",
                  tmp_path / "afile" / "x.usda", message="is not a folder")


def _no_bigger_than(nbytes):
    def limit():
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() then fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


def test_a_full_disk_is_one_line_and_exit_2_and_leaves_nothing(ball_shot, tmp_path):
    out = tmp_path / "out"
    result = subprocess.run(
        [sys.executable, "-m", "palooza", "roll", str(ball_shot), "--ball", "/World/Ball",
         "-o", str(out / "r.usda")], capture_output=True, text=True, timeout=120,
        preexec_fn=_no_bigger_than(2000))
    assert result.returncode == 2, result.stderr
    assert "could not write" in error_line(result.stderr)
    assert listing(out) == []


NEEDS_BUNDLE = pytest.mark.skipif(
    not (Path(demo.__file__).parents[1] / "viewer/static/index.html").is_file(),
    reason="the viewer bundle is not built")


@NEEDS_BUNDLE
def test_a_port_in_use_is_one_line_and_exit_2(capsys):
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        fails_cleanly(capsys, "view", "--port", port, "--no-browser",
                      message=f"cannot serve on 127.0.0.1:{port}")


# 2. No input is ever overwritten


@pytest.mark.parametrize("argv, victim", [
    (["orient", "{d}/rolled.usda", "--prim", "/World/Rhino", "--ball", "/World/Ball",
      "-o", "{d}/shot.usda"], "shot.usda"),
    (["float-report", "{d}/shot.usda", "--ground", "/World/Ground", "--png", "{d}/shot.usda"],
     "shot.usda"),
    (["cycle", "{d}/rigged.usda", "--prim", "/World/Rhino", "--stride", "1",
      "--cycle-length", "8", "--asset", "{d}/walk.usda", "-o", "{d}/walk.usda"], "walk.usda"),
    (["cycle", "{d}/walking.usda", "--prim", "/World/Rhino", "--stride", "1",
      "--cycle-length", "8", "-o", "{d}/walk.usda"], "walk.usda"),
    (["roll", "{d}/rolled.usda", "--ball", "/World/Ball", "-o", "{d}/link.usda"],
     "shot.usda"),
])
def test_no_output_overwrites_a_file_the_input_depends_on(shots, capsys, argv, victim):
    (shots / "link.usda").symlink_to(shots / "shot.usda")
    before = {p.name: p.read_bytes() for p in shots.iterdir() if p.is_file()}
    fails_cleanly(capsys, *[a.format(d=shots) for a in argv],
                  message="output would overwrite the input")
    assert {p.name: p.read_bytes() for p in shots.iterdir() if p.is_file()} == before
    assert (shots / victim).is_file()


def dented_grid(n=8):
    """(V, quads) of an n x n grid of quads with its middle vertex pushed down."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    V = np.c_[i.ravel(), j.ravel(), np.zeros(i.size)].astype(float) / n
    V[(n + 1) * (n // 2) + n // 2, 2] = -0.2
    k = (np.arange(n)[:, None] * (n + 1) + np.arange(n)).ravel()
    return V, np.c_[k, k + n + 1, k + n + 2, k + 1]


def write_obj(path, V, F):
    path.write_text("".join(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in V)
                    + "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in F))
    return path


def test_dent_output_may_not_overwrite_its_region_file(tmp_path, capsys):
    mesh = write_obj(tmp_path / "grid.obj", *dented_grid())
    region = tmp_path / "reg.obj"
    region.write_text("30\n31\n39\n40\n")
    before = region.read_bytes()
    fails_cleanly(capsys, "dent", mesh, "--region", region, "-o", region,
                  message="overwrite the input")
    assert region.read_bytes() == before


# 3. Modes


def test_outputs_get_the_umask_mode_and_a_replaced_file_keeps_its_own(ball_shot, tmp_path):
    out = tmp_path / "r.usda"
    old = os.umask(0o022)
    try:
        assert run("roll", ball_shot, "--ball", "/World/Ball", "-o", out) == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o644
        out.chmod(0o640)
        assert run("roll", ball_shot, "--ball", "/World/Ball", "-o", out) == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o640
    finally:
        os.umask(old)


# 4. Signals


def _long_shot(path, frames=40_000):
    t = np.arange(frames, dtype=float)
    positions = np.stack((0.01 * t, np.full_like(t, 0.5), np.zeros_like(t)), axis=1)
    return write_ball_shot(path, frames=t, positions=positions, parent_xform=False)


@pytest.fixture(scope="module")
def long_shot(tmp_path_factory):
    return _long_shot(tmp_path_factory.mktemp("long") / "long.usdc")


# SIGINT, and every stage of a write, are in test_atomic_writer.py.
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_mid_write_leaves_no_temporary_and_exits_128_plus_n(long_shot, tmp_path,
                                                                      signum):
    out = tmp_path / "big"
    proc = subprocess.Popen([sys.executable, "-m", "palooza", "roll", str(long_shot),
                             "--ball", "/World/Ball", "-o", str(out / "r.usdc")],
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list(out.glob(".r.*")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, "the write finished before the signal could be sent"
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, err
    assert "interrupted" in error_line(err)
    assert listing(out) == []


# 5. Nothing non-finite is ever written


def _far_ball(path):
    positions = np.stack((np.linspace(0, 3, 24), np.full(24, 0.5), np.zeros(24)), axis=1)
    positions[12, 0] = 1e300
    return write_ball_shot(path, positions=positions, parent_xform=False)


@pytest.mark.parametrize("argv, message", [
    (["roll", "{far}", "--ball", "/World/Ball"], "/World/Ball has a position of 1e+300"),
    (["cycle", "{far}", "--prim", "/World/Ball", "--stride", "1", "--cycle-length", "8"],
     "a position of 1e+300"),
    (["contact", "{far}", "--ground", "/World/Ground", "--ball", "/World/Ball"],
     "a position of 1e+300"),
    (["rig", "{shot}", "--ball", "/World/Ball", "--character", "/World/Rhino",
      "--guide", "/World/Rhino/Hand@nan,0"], "must be a finite number (got 'nan')"),
    (["cycle", "{shot}", "--prim", "/World/Ball", "--stride", "1", "--cycle-length", "8",
      "--start", "nan"], "Invalid value for '--start'"),
    (["roll", "{ground}", "--ball", "/World/Ball", "--ground", "/World/Ground",
      "--tolerance", "nan"], "Invalid value for '--tolerance'"),
    (["roll", "{ground}", "--ball", "/World/Ball", "--ground", "/World/Ground",
      "--tolerance", "-1"], "must be a finite number >= 0"),
    (["rig", "{shot}", "--ball", "/World/Ball", "--character", "/World/Rhino",
      "--thickness", "-1"], "Invalid value for '--thickness'"),
])
def test_non_finite_or_out_of_range_input_is_refused_before_writing(tmp_path, capsys, argv,
                                                                      message):
    far = _far_ball(tmp_path / "far.usda")
    ground = demo.build(tmp_path / "ground.usda")
    if "{far}" in argv and "contact" in argv:
        far = edited_demo(tmp_path / "farground.usda", lambda s: UsdGeom.Xformable(
            s.GetPrimAtPath(demo.BALL)).GetOrderedXformOps()[0].Set(
                Gf.Vec3d(1e300, 0, 0), Usd.TimeCode(10)))
    shot = write_ball_shot(tmp_path / "shot.usda")
    before = listing(tmp_path)
    fails_cleanly(capsys, *[a.format(far=far, shot=shot, ground=ground) for a in argv],
                  "-o", tmp_path / "out.usda", message=message)
    assert listing(tmp_path) == before


# 6. Work and memory are bounded


@pytest.mark.parametrize("argv, message", [
    (["orient", "{d}/rolled.usda", "--prim", "/World/Rhino", "--ball", "/World/Ball",
      "--smoothing", "1e9", "-o", "{t}/o.usda"], "smoothing 1e+09"),
    (["retime", "{d}/shot.usda", "--prim", "/World/Ball", "--stride", "1e-6",
      "--cycle-length", "8", "-o", "{t}/o.usda"], "stride 1e-06"),
    (["float-report", "{d}/shot.usda", "--ground", "/World/Ground", "--density", "300"],
     "density 300"),
    (["roll", "{t}/long.usda", "--ball", "/World/Ball", "-o", "{t}/o.usda"],
     "from time 0 to 1e+09"),
])
def test_work_past_the_memory_budget_is_refused_first_naming_the_option(demo_dir, tmp_path,
                                                                         capsys, argv, message):
    write_ball_shot(tmp_path / "long.usda", frames=[0, 1e9],
                    positions=[[0, 0.5, 0], [1, 0.5, 0]])
    line = fails_cleanly(capsys, *[a.format(d=demo_dir, t=tmp_path) for a in argv],
                         message=message)
    assert "over the memory budget of 4 GiB" in line and "--max-memory" in line
    assert not (tmp_path / "o.usda").exists()


def test_the_budget_is_raised_or_lowered_by_option_or_environment(ball_shot, tmp_path, capsys,
                                                                  monkeypatch):
    out = tmp_path / "r.usda"
    fails_cleanly(capsys, "--max-memory", "10K", "roll", ball_shot, "--ball", "/World/Ball",
                  "-o", out, message="over the memory budget of 10 KiB")
    monkeypatch.setenv("PALOOZA_MAX_MEMORY", "1K")
    fails_cleanly(capsys, "roll", ball_shot, "--ball", "/World/Ball", "-o", out,
                  message="over the memory budget of 1 KiB")
    assert run("--max-memory", "1G", "roll", ball_shot, "--ball", "/World/Ball", "-o", out) == 0
    assert out.is_file()


def test_a_degenerate_ground_transform_is_an_input_error(tmp_path, capsys):
    flat = edited_demo(tmp_path / "flat.usda", lambda s: UsdGeom.Xformable(
        s.GetPrimAtPath(demo.GROUND)).AddScaleOp().Set(Gf.Vec3f(0, 0, 0)))
    fails_cleanly(capsys, "contact", flat, "--ground", demo.GROUND, "--ball", demo.BALL,
                  "-o", tmp_path / "o.usda", message="degenerate transform")


def test_huge_ground_coordinates_are_an_input_error(tmp_path, capsys):
    def huge(stage):
        attr = UsdGeom.Mesh(stage.GetPrimAtPath(demo.GROUND)).GetPointsAttr()
        attr.Set(np.asarray(attr.Get()) * np.float32(1e30))
    far = edited_demo(tmp_path / "huge.usda", huge)
    fails_cleanly(capsys, "float-report", far, "--ground", demo.GROUND,
                  message="palooza works with finite coordinates within +-1e+09")


# 7. Bad files are input errors, never other exceptions


@pytest.mark.parametrize("content", [b"garbage \x00\x01 not usd", b"#usda 1.0\n(\n  upAx"])
def test_a_garbage_or_truncated_cycle_asset_is_an_input_error(shots, capsys, content):
    (shots / "bad.usda").write_bytes(content)
    fails_cleanly(capsys, "cycle", shots / "rigged.usda", "--prim", "/World/Rhino",
                  "--stride", "1", "--cycle-length", "8", "--asset", shots / "bad.usda",
                  "-o", shots / "o.usda", message="bad.usda: not a readable USD file")


def _ply(path, V, F, claim=None, cut=0):
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {claim or len(V)}\n"
              "property float x\nproperty float y\nproperty float z\n"
              f"element face {len(F)}\nproperty list uchar int vertex_indices\nend_header\n")
    body = np.asarray(V, "<f4").tobytes() + b"".join(
        np.uint8(len(f)).tobytes() + np.asarray(f, "<i4").tobytes() for f in F)
    path.write_bytes(header.encode() + body[:len(body) - cut])
    return path


@pytest.mark.parametrize("claim, cut", [(None, 7), (10_000, 0)])
def test_a_truncated_or_overclaiming_ply_is_an_input_error(tmp_path, capsys, claim, cut):
    V = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    mesh = _ply(tmp_path / "m.ply", V, [[0, 1, 2, 3]], claim, cut)
    (tmp_path / "r.txt").write_text("0\n")
    fails_cleanly(capsys, "dent", mesh, "--region", tmp_path / "r.txt", "-o",
                  tmp_path / "o.ply", message="m.ply")


def test_a_region_of_every_vertex_is_an_input_error(tmp_path, capsys):
    V, F = dented_grid()
    mesh = write_obj(tmp_path / "grid.obj", V, F)
    (tmp_path / "all.txt").write_text("\n".join(map(str, range(len(V)))))
    fails_cleanly(capsys, "dent", mesh, "--region", tmp_path / "all.txt", "-o",
                  tmp_path / "o.obj", message="region")


def test_a_string_primvar_region_is_an_input_error(tmp_path, capsys):
    V, F = dented_grid()
    stage = Usd.Stage.CreateNew(str(tmp_path / "limb.usda"))
    mesh = UsdGeom.Mesh.Define(stage, "/Limb")
    mesh.CreatePointsAttr([Gf.Vec3f(*map(float, v)) for v in V])
    mesh.CreateFaceVertexCountsAttr([4] * len(F))
    mesh.CreateFaceVertexIndicesAttr([int(i) for i in F.ravel()])
    UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("mask", Sdf.ValueTypeNames.StringArray,
                                            UsdGeom.Tokens.vertex).Set(["a"] * len(V))
    stage.GetRootLayer().Save()
    fails_cleanly(capsys, "dent", tmp_path / "limb.usda", "--region", "primvars:mask",
                  "-o", tmp_path / "o.usda", message="not numbers")


# 8. User text is printed as it is


@pytest.mark.parametrize("text", ["x/[/].usda", "[red]x[/red].usda", ":smile:.usda",
                                  "r[bold]x.usda"])
def test_paths_are_printed_as_typed_never_as_markup(tmp_path, capsys, text):
    fails_cleanly(capsys, "roll", tmp_path / text, "--ball", "/World/Ball", "-o",
                  tmp_path / "o.usda", message=f"{tmp_path / text}: no such file")
    shot = write_ball_shot(tmp_path / "shot.usda")
    assert run("roll", shot, "--ball", "/World/Ball", "-o", tmp_path / text) == 0
    assert f"-> {tmp_path / text}" in capsys.readouterr().out
    assert (tmp_path / text).is_file()


def test_a_prim_path_with_brackets_is_reported_as_typed(ball_shot, tmp_path, capsys):
    fails_cleanly(capsys, "roll", ball_shot, "--ball", "/World/[/]", "-o",
                  tmp_path / "o.usda", message="'/World/[/]' is not an absolute prim path")


# 10. Clean messages, and the demo keeps a folder's files


def test_no_warning_precedes_an_error_or_a_result(tmp_path, shots, capfd):
    flat_ball = edited_demo(tmp_path / "flat.usda", lambda s: UsdGeom.Xformable(
        s.GetPrimAtPath(demo.BALL)).AddScaleOp().Set(Gf.Vec3f(0, 0, 0)))
    obj = tmp_path / "far.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 1e300 1 0\nv 0 1 0\nf 1 2 3 4\n")
    (tmp_path / "r.txt").write_text("0\n")
    cases = {
        "scale-0 ball": (["roll", flat_ball, "--ball", demo.BALL], 2, "degenerate transform"),
        "huge forward": (["orient", shots / "rolled.usda", "--prim", demo.CHARACTER, "--ball",
                          demo.BALL, "--forward", "1e308,0,1e308"], 0, ""),
        "1e300 vertex": (["dent", obj, "--region", tmp_path / "r.txt"], 2,
                         "vertex coordinate of 1e+300"),
        "ill-formed path": (["roll", shots / "shot.usda", "--ball", "World//x"], 2,
                            "is not an absolute prim path"),
        "forward along up": (["orient", shots / "rolled.usda", "--prim", demo.CHARACTER,
                              "--ball", demo.BALL, "--forward", "+Y"], 2,
                             "forward (0, 1, 0) and up (0, 1, 0) must be perpendicular"),
    }
    for name, (argv, status, message) in cases.items():
        out = tmp_path / ("o.obj" if "dent" in argv else "o.usda")
        returned = run(*argv, "-o", out)
        err = capfd.readouterr().err  # the file descriptor: USD's C++ warnings too
        assert returned == status, (name, err)
        if status:
            assert message in error_line(err), name
        else:
            assert err == "", (name, err)


@NEEDS_BUNDLE
def test_view_of_a_ground_with_an_infinite_point_is_one_line(tmp_path, capfd):
    def infinite(stage):
        attr = UsdGeom.Mesh(stage.GetPrimAtPath(demo.GROUND)).GetPointsAttr()
        points = np.array(attr.Get())
        points[5, 1] = np.inf
        attr.Set(points)
    shot = edited_demo(tmp_path / "inf.usda", infinite)
    assert run("view", shot, "--no-browser") == 2
    assert "non-finite point (inf)" in error_line(capfd.readouterr().err)


def test_demo_refuses_a_folder_with_files_unless_forced(tmp_path, capsys):
    (tmp_path / "shot.usda").write_text("mine")
    fails_cleanly(capsys, "demo", "--out", tmp_path, message="--force")
    assert (tmp_path / "shot.usda").read_text() == "mine"
    assert run("demo", "--out", tmp_path, "--force") == 0
    assert (tmp_path / "walking.usda").is_file()


# Issue 14: usage errors keep click's hint


def test_usage_errors_keep_clicks_help_hint(ball_shot, capsys):
    assert run("roll", ball_shot, "--bal", "/World/Ball") == 2
    err = capsys.readouterr().err
    assert err.splitlines() == ["error: No such option '--bal'. Did you mean '--ball'?",
                                "Try 'palooza roll --help' for help."]
