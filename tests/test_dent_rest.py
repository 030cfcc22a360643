"""The rest-pose mode of dent pulling and the Delta Mush baseline: a posed, dented frame
of a detailed rest surface comes back with the rest's detail and without the dent."""

import numpy as np
import pytest
from dent_cases import grid_faces

from palooza import PaloozaError
from palooza.dent import Puller, pull
from palooza.dent.rest import RestFill
from palooza.polymesh import triangulate


def bumpy_sheet(n=41, seed=4, centre=(0.1, -0.05)):
    """A sheet with wrinkles (the rest's detail), a pose bending it over a cylinder, and
    a pit pressed into the posed sheet along its normals at ``centre``; returns rest,
    posed, dented, faces and the region around the pit."""
    rng = np.random.default_rng(seed)
    x, y = (c.ravel() for c in np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n)))
    k = rng.normal(size=(12, 2)) * 9.0
    wrinkles = 0.01 * np.sum(np.sin(np.c_[x, y] @ k.T + rng.uniform(0, 6, 12)), axis=1)
    rest = np.c_[x, y, wrinkles]
    bend = 0.6
    a, r = bend * rest[:, 0], 1.0 / bend - rest[:, 2]
    posed = np.c_[r * np.sin(a), rest[:, 1], 1.0 / bend - r * np.cos(a)]
    normal = np.c_[-np.sin(a), np.zeros_like(a), np.cos(a)]
    d2 = (x - centre[0]) ** 2 + (y - centre[1]) ** 2
    dented = posed - (0.06 * np.clip(1 - d2 / 0.09, 0, None) ** 3)[:, None] * normal
    return rest, posed, dented, grid_faces(n, n), d2 < 0.2


def rms(X, truth, region):
    return float(np.sqrt(np.mean(np.sum((X - truth)[region] ** 2, axis=1))))


def test_an_undented_region_under_a_rigid_or_affine_pose_comes_back_to_rounding():
    rest, _, _, F, region = bumpy_sheet()
    turn = np.linalg.qr(np.random.default_rng(2).normal(size=(3, 3)))[0]
    for matrix in (turn, turn @ np.diag([1.3, 0.8, 1.1])):
        posed = rest @ matrix.T + [0.3, -2.0, 1.0]
        assert np.abs(pull(posed, F, region, rest=rest) - posed).max() < 1e-12
        # Without the rest pose the fill erases the wrinkles.
        assert np.abs(pull(posed, F, region) - posed).max() > 1e-3


def test_rest_mode_removes_the_dent_and_keeps_the_wrinkles_far_better_than_delta_mush():
    rest, posed, dented, F, region = bumpy_sheet()
    dent = rms(dented, posed, region)
    kept = rms(pull(dented, F, region, rest=rest), posed, region)
    mush = min(rms(pull(dented, F, region, method="deltamush", iterations=k, rest=rest),
                   posed, region) for k in (5, 20, 100, 500))
    free = rms(pull(dented, F, region), posed, region)
    assert kept < 0.05 * dent
    assert kept < 0.2 * mush < 0.2 * dent
    assert kept < 0.2 * free


@pytest.mark.parametrize("method", ["fair", "deltamush"])
def test_the_rest_modes_pull_a_dent_that_runs_to_the_meshs_open_border(method):
    """The pit sits on the sheet's edge, and the region runs over it: the region's own
    border vertices move too (they were held, and kept the dent's full depth there)."""
    rest, posed, dented, F, region = bumpy_sheet(centre=(0.95, 0.0))
    on_border = region & (np.abs(rest[:, 0]) == 1.0)
    depth = np.linalg.norm(dented - posed, axis=1)
    assert depth[on_border].max() > 0.5 * depth.max()
    iterations = {"fair": None, "deltamush": 200}[method]
    error = np.linalg.norm(pull(dented, F, region, method, iterations, rest) - posed, axis=1)
    assert error[on_border].max() < {"fair": 0.05, "deltamush": 0.5}[method] * depth.max()


def test_delta_mush_with_its_border_pinned_holds_the_regions_border_vertices():
    rest, _, dented, F, region = bumpy_sheet(centre=(0.95, 0.0))
    on_border = region & (np.abs(rest[:, 0]) == 1.0)
    pinned = pull(dented, F, region, "deltamush", 200, rest, pin_border=True)
    np.testing.assert_array_equal(pinned[on_border], dented[on_border])
    assert np.abs(pinned - dented)[region & ~on_border].max() > 1e-3


def test_a_dent_running_past_the_region_is_not_carried_in_by_the_rings_slope():
    """The region stops short of the dent, inside the rings the pose is fitted on: a
    fill from those rings carried the dent's slope inward (0.71 of the biharmonic fill's
    error on this sheet); filled from beyond them, with the rings' dent tapered in, the
    pull ends below half of it, and a Puller still gives pull on each frame."""
    rest, posed, dented, F, _ = bumpy_sheet()
    region = (rest[:, 0] - 0.1) ** 2 + (rest[:, 1] + 0.05) ** 2 < 0.03
    kept = rms(pull(dented, F, region, rest=rest), posed, region)
    assert kept < 0.5 * rms(pull(dented, F, region, method="biharmonic"), posed, region)
    puller = Puller(dented, F, region, rest=rest)
    for P in (posed + t * (dented - posed) for t in (1.0, 0.5, 1.5)):
        np.testing.assert_allclose(puller(P), pull(P, F, region, rest=rest), rtol=0, atol=1e-13)


def test_the_rest_mode_fits_a_cubic_map_where_it_validates_better():
    """A twist about the sheet's x axis by 0.6 x radians takes y to y cos(0.6 x): past a
    quadratic map of the rest that leaves a cubic term, which the cubic map takes. On
    the undented, twisted sheet the region comes back ten times nearer the frame."""
    rest, _, _, F, region = bumpy_sheet()
    x, y, z = rest.T
    a = 0.6 * x
    twisted = np.c_[x, y * np.cos(a) - z * np.sin(a), y * np.sin(a) + z * np.cos(a)]
    quadratic = RestFill(rest, triangulate(F), region, twisted, degree=2)(twisted)
    assert rms(pull(twisted, F, region, rest=rest), twisted, region) \
        < 0.2 * rms(quadratic, twisted, region)


def test_rest_mode_with_soft_weights_scales_how_far_each_vertex_moves():
    rest, _, dented, F, region = bumpy_sheet()
    weights = np.where(region, 0.5, 0.0)
    hard = pull(dented, F, region, rest=rest)
    np.testing.assert_allclose(pull(dented, F, weights, rest=rest) - dented,
                               0.5 * (hard - dented), atol=1e-12)


@pytest.mark.parametrize("method", ["fair", "deltamush"])
def test_a_rest_mode_puller_gives_pull_on_each_frame(method):
    rest, posed, dented, F, region = bumpy_sheet()
    frames = [posed + t * (dented - posed) for t in (1.0, 0.5, 1.5)]
    puller = Puller(frames[0], F, region, method=method, rest=rest)
    for P in frames:
        np.testing.assert_allclose(puller(P), pull(P, F, region, method=method, rest=rest),
                                   rtol=0, atol=1e-13)


def test_delta_mush_restores_a_rigidly_moved_rest_exactly():
    rest, _, _, F, region = bumpy_sheet()
    turn = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))[0]
    moved = rest @ turn.T + [1.0, 0.0, -1.0]
    X = pull(moved, F, region, method="deltamush", iterations=20, rest=rest)
    assert np.abs(X - moved).max() < 1e-12
    # Its smoothing alone, without the deltas, would flatten the wrinkles.
    assert np.abs(pull(moved, F, region, method="laplacian", iterations=20) - moved).max() > 1e-3


@pytest.mark.parametrize("method, rest, message", [
    ("deltamush", None, "needs the rest pose"),
    ("laplacian", "rest", "takes no rest pose"),
    ("fair", "short", "shaped like the mesh"),
])
def test_a_missing_or_unusable_rest_pose_is_a_clear_error(method, rest, message):
    V, _, _, F, region = bumpy_sheet(n=11)
    rest = {"rest": V, "short": V[:-1]}.get(rest)
    with pytest.raises(PaloozaError, match=message):
        pull(V, F, region, method=method, rest=rest)


def test_a_frame_with_nan_is_a_clear_error_for_a_puller():
    rest, posed, dented, F, region = bumpy_sheet(n=11)
    puller = Puller(dented, F, region)
    bad = dented.copy()
    bad[3] = np.nan
    with pytest.raises(PaloozaError, match="NaN"):
        puller(bad)


def test_a_region_covering_nearly_all_of_a_small_mesh_is_pulled():
    # Too few rings around it to fit a cubic base: the base is no candidate (it crashed).
    _, _, dented, F, region = bumpy_sheet(n=11)
    X = pull(dented, F, region)
    assert np.isfinite(X).all() and np.abs(X - dented).max() > 0.0
