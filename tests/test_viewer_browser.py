"""The viewer in a real browser (headless Chromium, WebGL2 on SwiftShader): the GPU
surface is palooza.subdiv's limit surface, without cracks, culled as the camera moves,
and below the polygon stand-in where that is convex."""

import numpy as np
import pytest
from pxr import UsdGeom
from viewer_support import (
    browser,
    grid_mesh,
    quad_split,
    require_browser,
    rolling_hills,
    screenshot_rgb,
    terrain_with_triangles,
    viewer_page,
    write_shot,
)

from palooza.apps.viewer.scene import drawing_table
from palooza.subdiv.basis import patch_weights
from palooza.usd.mesh import subdiv_mesh
from palooza.usd.stage import open_stage

require_browser()

BACKGROUND = (0.0, 0.0, 1.0)
SURFACE = (1.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def chromium():
    with browser() as b:
        yield b


@pytest.fixture(scope="module")
def hills(tmp_path_factory):
    """Hilly all-quad terrain with extraordinary vertices: isolated patches of many sizes."""
    points, counts, indices = quad_split(*terrain_with_triangles(8))
    return write_shot(tmp_path_factory.mktemp("hills") / "hills.usda", points, counts, indices)


def expected_st(i, j, n, m):
    """Local (s, t) of grid vertex (i, j) of an n-grid with edge levels m (the stitching spec)."""
    st = np.stack([i / n, j / n], axis=1)

    def snap(k, level):
        return ((2 * k * level + n) // (2 * n)) / level

    for side, (on, axis, k) in enumerate(
        [(j == 0, 0, i), (i == n, 1, j), (j == n, 0, i), (i == 0, 1, j)]
    ):
        st[on, axis] = snap(k, m[:, side])[on]
    return st


def test_vertex_shader_surface_matches_the_engine_within_1e4_of_the_diagonal(chromium, hills):
    mesh, points = ground_mesh(hills)
    with viewer_page(chromium, hills) as (page, pkg):
        table = drawing_table(mesh)
        assert pkg.meta["ground"]["patchCount"] == len(table)
        rng = np.random.default_rng(5)
        k = 4000
        patch = rng.integers(0, len(table), k)
        n = rng.integers(1, 65, k)
        i, j = rng.integers(0, n + 1), rng.integers(0, n + 1)
        m = np.minimum(n[:, None], 2 ** rng.integers(0, 7, (k, 4)))
        gpu = np.array(
            page.evaluate(
                "q => palooza.evaluateGrid(q)",
                {
                    "patch": patch.tolist(),
                    "i": i.tolist(),
                    "j": j.tolist(),
                    "n": n.tolist(),
                    "m": m.reshape(-1).tolist(),
                },
            )
        ).reshape(k, 5)
    st = expected_st(i, j, n, m)
    np.testing.assert_allclose(gpu[:, 3:], st, atol=1e-6)
    u = table.origin[patch, 0] + table.size[patch] * st[:, 0]
    v = table.origin[patch, 1] + table.size[patch] * st[:, 1]
    cpu = mesh.evaluate(table.face[patch], u, v)[0]
    diagonal = np.linalg.norm(np.ptp(points, axis=0))
    error = np.linalg.norm(gpu[:, :3] - cpu, axis=1).max() / diagonal
    # The same patches on the CPU: what float32 on the GPU adds to the end caps' error.
    cv = table.control_vertices(mesh.points)[table.cvs[patch]]
    drawn = np.einsum("nk,nkc->nc", patch_weights(st[:, 0], st[:, 1])[0], cv)
    gpu_only = np.linalg.norm(gpu[:, :3] - drawn, axis=1).max() / diagonal
    print(
        f"GPU vs engine: max |P| error {error:.2e} of the diagonal over {k} vertices "
        f"({gpu_only:.2e} against the same patches in float64)"
    )
    assert error < 1e-4
    assert gpu_only < 1e-6


def ground_mesh(shot, frame=1):
    """The engine's Mesh of the shot's /World/Ground and its points."""
    stage = open_stage(shot)
    prim = stage.GetPrimAtPath("/World/Ground")
    points = np.asarray(UsdGeom.Mesh(prim).GetPointsAttr().Get(frame), dtype=float)
    return subdiv_mesh(prim, frame), points


def holes(rgb):
    """Background pixels below surface pixels in the same column.

    Seen from above with the camera upright, a height field covers, in every column, a
    run that reaches the bottom of the image: a background pixel under a surface pixel
    is a hole in the drawn surface.
    """
    surface = np.all(np.abs(rgb.astype(int) - np.array(SURFACE) * 255) < 40, axis=-1)
    covered_above = np.maximum.accumulate(surface, axis=0)
    return covered_above & ~surface


FLAT = {
    "shading": "flat",
    "standin": "off",
    "actors": False,
    "contacts": False,
    "panels": False,
    "background": BACKGROUND,
    "surfaceColor": SURFACE,
}


def test_no_background_pixel_inside_the_surface_at_mixed_resolutions(chromium, hills):
    with viewer_page(chromium, hills, size=(640, 400)) as (page, _):
        page.evaluate("d => palooza.setDisplay(d)", FLAT)
        page.evaluate("palooza.setCamera([-9.5, 2.6, -9.5], [4, -0.5, 4])")
        for error_px in (1.0, 3.0):
            stats = page.evaluate("px => palooza.setErrorPx(px)", error_px)
            levels = page.evaluate("palooza.levelHistogram()")
            rgb = screenshot_rgb(page)
            assert len(levels["grid"]) >= 3 and len(levels["edge"]) >= 3, levels
            assert stats["patchesDrawn"] > 0
            assert (rgb[-1] != np.array(BACKGROUND) * 255).any(), (
                "the surface should fill the bottom"
            )
            assert holes(rgb).sum() == 0, (
                f"{holes(rgb).sum()} background pixels inside at {error_px} px"
            )


def test_crack_check_sees_the_cracks_of_unstitched_levels(chromium, hills):
    with viewer_page(chromium, hills, size=(640, 400)) as (page, _):
        page.evaluate("d => palooza.setDisplay(d)", FLAT)
        page.evaluate("palooza.setCamera([-9.5, 2.6, -9.5], [4, -0.5, 4])")
        page.evaluate("palooza.setStitching(false)")
        page.evaluate("palooza.setErrorPx(6)")
        assert holes(screenshot_rgb(page)).sum() > 0


def test_culling_counts_follow_the_camera(chromium, hills):
    with viewer_page(chromium, hills) as (page, pkg):
        total = pkg.meta["ground"]["patchCount"]
        overview = page.evaluate("palooza.setCamera([0, 30, 0.01], [0, 0, 0])")
        corner = page.evaluate("palooza.setCamera([-9, 1.5, -9], [-12, 0, -12])")
        below = page.evaluate("palooza.setCamera([0, -30, 0.01], [0, 0, 0])")
    for s in (overview, corner, below):
        assert s["patchesDrawn"] + s["patchesCulled"] == s["patchesTotal"] == total
    assert overview["patchesCulled"] == 0
    assert corner["culledFrustum"] > total / 2 and corner["patchesDrawn"] < total / 4
    assert below["culledBack"] > 0.9 * total and below["patchesDrawn"] < 0.1 * total
    assert (
        corner["triangles"] < overview["triangles"]
        or corner["patchesDrawn"] < overview["patchesDrawn"]
    )


def test_limit_surface_lies_below_a_convex_stand_in_and_above_a_concave_one(chromium, tmp_path):
    def bump(x, z):
        return 3.0 * np.exp(-((x - 4) ** 2 + z**2) / 6.0) - 3.0 * np.exp(
            -((x + 4) ** 2 + z**2) / 6.0
        )

    points, counts, indices = grid_mesh(10, height=bump)
    shot = write_shot(tmp_path / "bump.usda", points, counts, indices)
    with viewer_page(chromium, shot, size=(400, 400)) as (page, _):
        page.evaluate("d => palooza.setDisplay(d)", dict(FLAT, standin="solid"))
        page.evaluate("palooza.setCamera([0, 40, 0.001], [0, 0, 0])")
        rgb = screenshot_rgb(page).astype(int)
    h, w = rgb.shape[:2]
    # Hill top at x = +4 and valley at x = -4; the view looks down -y with +z down the image.
    hill = rgb[h // 2, int(w / 2 + w * 4 / 2 / (40 * np.tan(np.radians(22.5))))]
    valley = rgb[h // 2, int(w / 2 - w * 4 / 2 / (40 * np.tan(np.radians(22.5))))]
    standin = np.array([0xD0, 0x40, 0x40])
    assert np.abs(hill - standin).max() < 30, (
        f"stand-in should hide the limit at the hill top: {hill}"
    )
    assert np.abs(valley - np.array(SURFACE) * 255).max() < 30, (
        f"limit should show in the valley: {valley}"
    )


def test_animated_ground_moves_on_screen_with_its_frame(chromium, tmp_path):
    points, counts, indices = grid_mesh(6, height=rolling_hills)

    def lift(frame):
        return points + np.array([0.0, 0.5 * (frame - 1), 0.0])

    shot = write_shot(
        tmp_path / "lift.usda", points, counts, indices, frames=(1, 4), animate_ground=lift
    )
    tops = []
    with viewer_page(chromium, shot) as (page, _):
        page.evaluate("d => palooza.setDisplay(d)", FLAT)
        page.evaluate("palooza.setCamera([0, 1, -40], [0, 1, 0])")
        for frame in (1, 4):
            page.evaluate(f"palooza.setFrame({frame})")
            surface = np.all(screenshot_rgb(page) == np.array(SURFACE) * 255, axis=-1)
            tops.append(np.argmax(surface.any(axis=1)))
    # 1.5 units higher at 40 units: about 0.0375 / tan(22.5 deg) of half the image height.
    assert tops[0] - tops[1] > 0.5 * 0.0375 / np.tan(np.radians(22.5)) * 160


CAMERAS = [
    ([0, 30, 0.01], [0, 0, 0]),        # overview: nothing culled
    ([-9, 1.5, -9], [-12, 0, -12]),    # looking out of a corner: most outside the frustum
    ([-9.5, 2.6, -9.5], [4, -0.5, 4]),  # grazing across: levels from 1 to many
    ([0, -30, 0.01], [0, 0, 0]),       # from below: back faces
]


def drawn_rows(page):
    """What the page drew, by patch: (grid level, 4 edge levels, the draw's grid)."""
    rows = np.array(page.evaluate("palooza.drawnLevels()"), dtype=int).reshape(-1, 7)
    return {int(r[0]): r[1:] for r in rows}


def test_the_hierarchy_draws_every_patch_the_per_patch_culling_keeps_and_the_same_picture(
    chromium, hills
):
    with viewer_page(chromium, hills) as (page, _):
        # Lit, without the panels (whose timings differ from frame to frame).
        page.evaluate("d => palooza.setDisplay(d)", {"panels": False, "standin": "off"})
        page.evaluate("palooza.setErrorPx(1)")
        for eye, target in CAMERAS:
            drawn, stats, rgb = {}, {}, {}
            for mode in ("flat", "hierarchy"):
                page.evaluate(f"palooza.setCulling('{mode}')")
                stats[mode] = page.evaluate(f"palooza.setCamera({eye}, {target})")
                drawn[mode] = drawn_rows(page)
                rgb[mode] = screenshot_rgb(page).astype(int)
            flat, tree = drawn["flat"], drawn["hierarchy"]
            # Conservative: culled only with whole nodes outside or facing away.
            assert set(flat) <= set(tree), eye
            tree_stats = stats["hierarchy"]
            assert tree_stats["patchesDrawn"] == len(tree)
            assert tree_stats["patchesCulled"] == tree_stats["patchesTotal"] - len(tree)
            # Every draw's grid holds its patches' levels: nothing is clamped in the shader.
            for rows in (flat, tree):
                assert all(r[5] >= r[0] for r in rows.values()), eye
            assert all((tree[p][:5] == flat[p][:5]).all() for p in flat), eye
            assert tree_stats["nodesVisited"] > 0
            # Grids collapsed to each patch's level, and patches dropped in the shader, draw
            # what drawing each visible patch on its own grid does.
            assert (rgb["flat"] == rgb["hierarchy"]).all(), eye


def test_the_shader_computes_the_levels_lod_ts_computes_and_stays_within_its_bound(
    chromium, hills
):
    with viewer_page(chromium, hills) as (page, pkg):
        patches = list(range(pkg.meta["ground"]["patchCount"]))
        for px, stitch in ((1.0, True), (0.3, True), (1.0, False)):
            page.evaluate(f"palooza.setStitching({'true' if stitch else 'false'})")
            page.evaluate(f"palooza.setErrorPx({px})")
            page.evaluate("palooza.setCamera([-9.5, 2.6, -9.5], [4, -0.5, 4])")
            got = page.evaluate("p => palooza.evaluateLevels(p)", patches)
            gpu, cpu, bound = (np.array(got[k]).reshape(-1, 5) for k in ("gpu", "cpu", "bound"))
            assert len(np.unique(gpu[:, 0])) >= 3 and len(np.unique(gpu[:, 1:])) >= 3
            # float32 on the GPU, float64 here: the same but at a rounding boundary.
            assert (gpu == cpu).all(axis=1).mean() > 0.99, (px, stitch)
            assert (gpu <= bound).all(), (px, stitch)
