"""Shared set-up for the viewer tests: small USD shots and a headless Chromium page
(Debian's /usr/bin/chromium driven by playwright, WebGL2 on SwiftShader)."""

import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, Vt

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
BUNDLE = Path(__file__).parents[1] / "src/palooza/apps/viewer/static/index.html"
# The prims write_shot makes: what the viewer is asked to draw.
SHOT_PRIMS = {"ground": "/World/Ground", "ball": "/World/Ball", "character": "/World/Rhino"}


def grid_mesh(n, size=20.0, height=None):
    """Points, counts and indices of an n x n quad grid over [-size/2, size/2]^2 (Y up).

    height(x, z) gives the y of each vertex. Faces wind counter-clockwise seen from +y.
    """
    x, z = np.meshgrid(
        np.linspace(-size / 2, size / 2, n + 1), np.linspace(-size / 2, size / 2, n + 1)
    )
    y = np.zeros_like(x) if height is None else height(x, z)
    points = np.stack([x, y, z], -1).reshape(-1, 3)
    a = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).reshape(-1)
    indices = np.stack([a, a + n + 1, a + n + 2, a + 1], axis=1).reshape(-1)
    return points, np.full(n * n, 4), indices


def rolling_hills(x, z):
    return 1.2 * np.sin(0.6 * x) * np.cos(0.5 * z) + 0.3 * np.sin(2.3 * x + z)


def write_shot(path, points, counts, indices, ball=None, frames=(1, 24), animate_ground=None):
    """A Y-up shot with /World/Ground and optionally a UsdGeom.Sphere /World/Ball.

    ball: (radius, centres (F, 3)) keyed on frames; animate_ground(frame) -> points.
    """
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.SetStartTimeCode(frames[0])
    stage.SetEndTimeCode(frames[1])
    UsdGeom.Xform.Define(stage, "/World")
    ground = UsdGeom.Mesh.Define(stage, "/World/Ground")
    ground.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.catmullClark)
    ground.CreateFaceVertexCountsAttr(Vt.IntArray([int(c) for c in counts]))
    ground.CreateFaceVertexIndicesAttr(Vt.IntArray([int(i) for i in indices]))
    attr = ground.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(np.asarray(points, dtype=np.float32)))
    if animate_ground is not None:
        for f in range(frames[0], frames[1] + 1):
            attr.Set(Vt.Vec3fArray.FromNumpy(np.asarray(animate_ground(f), dtype=np.float32)), f)
    if ball is not None:
        radius, centres = ball
        sphere = UsdGeom.Sphere.Define(stage, "/World/Ball")
        sphere.CreateRadiusAttr(float(radius))
        op = sphere.AddTranslateOp()
        for f, c in zip(range(frames[0], frames[1] + 1), centres, strict=False):
            op.Set(Gf.Vec3d(*map(float, c)), f)
    stage.GetRootLayer().Save()
    return path


def require_browser():
    if not CHROMIUM.exists():
        pytest.skip("Debian's chromium is not installed (/usr/bin/chromium); CI installs it")
    if not BUNDLE.exists():
        pytest.skip("the viewer bundle is not built: run `make viewer`")
    return pytest.importorskip(
        "playwright.sync_api", reason="the playwright package is not installed"
    )


@contextmanager
def viewing(*args, timeout=60):
    """``palooza view ARGS --no-browser`` in a process of its own: yields the process and
    the first line it printed (its address). Leaving the block presses Ctrl-C and keeps
    the rest of what it printed in ``proc.output``; a process still running then (or
    after a failure inside the block) is killed."""
    proc = subprocess.Popen([sys.executable, "-m", "palooza", "view", *map(str, args),
                             "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = proc.stdout.readline()
        yield proc, line
        proc.send_signal(signal.SIGINT)
        proc.output, _ = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            proc.kill()


@contextmanager
def browser():
    """A headless Chromium on SwiftShader (never a downloaded browser)."""
    sync_api = require_browser()
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@contextmanager
def viewer_page(chromium, shot, size=(480, 320), **export):
    """A page showing ``shot`` served by a ViewerServer; yields (page, package)."""
    from palooza.apps.viewer.scene import export_scene
    from palooza.apps.viewer.server import ViewerServer, bundle_files

    pkg = export_scene(shot, **{**SHOT_PRIMS, **export})
    with ViewerServer(bundle_files(), pkg.files()) as server:
        page = chromium.new_page(viewport={"width": size[0], "height": size[1]})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(server.url)
        page.wait_for_function("window.palooza?.ready || window.paloozaError", timeout=120_000)
        failure = page.evaluate("window.paloozaError || null")
        assert failure is None and not errors, failure or errors
        try:
            yield page, pkg
        finally:
            page.close()


def screenshot_rgb(page):
    """(h, w, 3) uint8 pixels of the page."""
    import io

    from matplotlib.image import imread

    return (
        (imread(io.BytesIO(page.screenshot(type="png")), format="png")[..., :3] * 255)
        .round()
        .astype(np.uint8)
    )


def terrain_with_triangles(n=12):
    """A hilly n x n grid whose 3 x 3 block of quads from (3, 3) is split into triangles:
    extraordinary vertices, n-gon ptex faces and patches of several depths."""
    points, _, indices = grid_mesh(n, height=rolling_hills)
    faces = []
    for f, q in enumerate(indices.reshape(-1, 4).tolist()):
        r, c = divmod(f, n)
        faces += [q[:3], [q[0], q[2], q[3]]] if 3 <= r <= 5 and 3 <= c <= 5 else [q]
    return points, [len(f) for f in faces], [v for f in faces for v in f]


def quad_split(points, counts, indices):
    """Every polygon cut into quads at its centroid and edge midpoints (one linear
    Catmull-Clark step of the topology): an all-quad mesh of the same shape whose
    former n-gon centres and mixed vertices are extraordinary."""
    points = np.asarray(points, dtype=float)
    counts = np.asarray(counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    midpoint, new_points, faces = {}, [points], []
    n = len(points)

    def add(p):
        nonlocal n
        new_points.append(p[None])
        n += 1
        return n - 1

    for f, c in enumerate(counts):
        vs = [int(v) for v in indices[start[f] : start[f] + c]]
        centre = add(points[vs].mean(axis=0))
        mids = []
        for k in range(c):
            a, b = vs[k], vs[(k + 1) % c]
            e = (min(a, b), max(a, b))
            if e not in midpoint:
                midpoint[e] = add(0.5 * (points[a] + points[b]))
            mids.append(midpoint[e])
        faces += [[vs[k], mids[k], centre, mids[k - 1]] for k in range(c)]
    return np.concatenate(new_points), [4] * len(faces), [v for f in faces for v in f]


def triangulated(points, counts, indices):
    """Each quad of an all-quad mesh cut into two triangles along its first diagonal."""
    q = np.asarray(indices).reshape(-1, 4)
    tris = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]], axis=1).reshape(-1, 3)
    return points, [3] * len(tris), tris.reshape(-1).tolist()
