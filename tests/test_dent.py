"""Dent pulling: what ``palooza.dent.pull`` and its methods promise, on ground-truth cases."""

import numpy as np
import pytest
from conftest import squeezed_limb
from dent_cases import belly, elbow, grid_faces, neck, plane_trough

from palooza import PaloozaError
from palooza.dent import DEFAULT, METHODS, Puller, pull
from palooza.dent.fairing import (
    BASES,
    CANDIDATES,
    MARGIN,
    MARGINS,
    PolyharmonicFill,
    ValidatedFill,
    region_parts,
    validated_fill,
    validation_scores,
)
from palooza.dent.geodesic import dent_directions, total_curvature, trace_length
from palooza.dent.loft import LoftBase
from palooza.dent.pull import DentPatch
from palooza.polymesh import edge_table, face_arrays, half_edges, triangulate

FAST = {"geodesic": 5, "laplacian": 20, "taubin": 20, "flow": 3}


@pytest.fixture(scope="module")
def trough():
    return plane_trough(scale=0.4)


def rms(case, X):
    e = case.distance(X)[case.region]
    return float(np.sqrt(np.mean(e ** 2)))


def width(case, X):
    """Area deviating by more than 10% of the initial depth, relative to the dent's."""
    e0, e = case.distance(case.dented), case.distance(X)
    area = case.areas()
    threshold = 0.1 * e0.max()
    return area[e > threshold].sum() / area[e0 > threshold].sum()


@pytest.mark.parametrize("method", list(METHODS))
def test_only_region_vertices_move(trough, method):
    rest = trough.truth if method == "deltamush" else None
    X = pull(trough.dented, trough.F, np.flatnonzero(trough.region), method=method,
             iterations=FAST.get(method), rest=rest)
    np.testing.assert_array_equal(X[~trough.region], trough.dented[~trough.region])
    assert np.abs(X[trough.region] - trough.dented[trough.region]).max() > 1e-3


def test_soft_weights_scale_how_far_each_vertex_moves(trough):
    hard = pull(trough.dented, trough.F, trough.region)
    weights = np.where(trough.region, 0.25, 0.0)
    weights[np.flatnonzero(trough.region)[::2]] = 1.0
    soft = pull(trough.dented, trough.F, weights)
    moved = soft - trough.dented
    np.testing.assert_allclose(moved, weights[:, None] * (hard - trough.dented), atol=1e-12)
    assert np.abs(moved[weights == 0.25]).max() > 0.0


def test_default_fill_restores_a_planar_trough_exactly(trough):
    X = pull(trough.dented, trough.F, trough.region)
    assert DEFAULT == "fair"
    assert np.abs(X[:, 2]).max() < 1e-12 < np.abs(trough.dented[:, 2]).max()


def test_laplacian_on_a_plane_converges_to_the_plane(trough):
    depth = np.abs(trough.dented[:, 2]).max()
    X = pull(trough.dented, trough.F, trough.region, method="laplacian", iterations=3000)
    assert np.abs(X[:, 2]).max() < 1e-3 * depth


def test_laplacian_widens_the_dent_before_it_fills_it(trough):
    X = pull(trough.dented, trough.F, trough.region, method="laplacian", iterations=20)
    assert rms(trough, X) < rms(trough, trough.dented)
    assert width(trough, X) > 1.2


def test_taubin_shrinks_a_curved_region_less_than_laplacian():
    case = neck("along", scale=0.4)
    axis_distance = lambda X: np.linalg.norm(X[case.region] - case.truth[case.region], axis=1)  # noqa: E731
    lap = pull(case.truth, case.F, case.region, method="laplacian", iterations=50)
    tau = pull(case.truth, case.F, case.region, method="taubin", iterations=50)
    assert axis_distance(tau).mean() < 0.5 * axis_distance(lap).mean()


def test_implicit_curvature_flow_is_stable_at_huge_steps_and_flattens(trough):
    X = pull(trough.dented, trough.F, trough.region, method="flow", iterations=2, step=1e4)
    assert np.isfinite(X).all()
    assert np.abs(X[:, 2]).max() < 0.05 * np.abs(trough.dented[:, 2]).max()


def test_biharmonic_fill_reproduces_the_plane_and_is_direct(trough):
    X = pull(trough.dented, trough.F, trough.region, method="biharmonic")
    assert np.abs(X[:, 2]).max() < 1e-12


def test_total_curvature_of_a_polyline_sums_its_turning_angles():
    t = np.linspace(0.0, np.pi / 2, 50)
    arc = np.c_[np.cos(t), np.sin(t), np.zeros_like(t)]
    # 48 inner corners, each turning by the sampling step.
    assert total_curvature(arc) == pytest.approx(48 * (t[1] - t[0]), rel=1e-9)
    assert total_curvature(np.c_[t, t, t]) == pytest.approx(0.0, abs=1e-6)


def test_geodesic_direction_runs_across_the_trough_valley():
    trough = plane_trough(scale=0.6)
    idx = np.flatnonzero(trough.region)
    length = trace_length(trough.dented, trough.F, trough.region)
    d, _ = dent_directions(trough.dented, trough.F, idx, length)
    depth = trough.distance(trough.dented)[idx]
    # Near its ends the valley turns, so look at its middle (it runs along x).
    core = (depth > 0.3 * depth.max()) & (np.abs(trough.dented[idx, 0]) < 0.3)
    alignment = np.abs(np.sum(d[core] * trough.across[idx[core]], axis=1))
    assert np.mean(alignment > np.sqrt(0.5)) > 0.95
    assert alignment.mean() > 0.85


def best_rms(case, method, ladder):
    X, done, best = case.dented, 0, np.inf
    for count in ladder:
        X = pull(X, case.F, case.region, method=method, iterations=count - done)
        done = count
        best = min(best, rms(case, X))
    return best


def test_default_beats_the_smoothing_baselines_tenfold_on_a_dented_belly():
    case = belly(scale=0.5)
    default = rms(case, pull(case.dented, case.F, case.region))
    ladders = {"laplacian": [1, 5, 20, 100], "taubin": [1, 5, 20, 100], "flow": [1, 3]}
    baselines = {m: best_rms(case, m, ladder) for m, ladder in ladders.items()}
    assert all(default < 0.1 * value for value in baselines.values()), (default, baselines)


def test_the_safe_fill_is_kept_where_a_candidate_validates_better_but_not_by_the_margin():
    # The coarse neck: the torus of the bend validates at 0.005 and 0.03 of the safe
    # fill on the two smaller holes, but 0.52 on the largest, which reaches the tube's
    # straight part.
    case = neck("across", scale=0.5)
    patch = DentPatch(case.dented, case.F, case.region)
    V = patch.V[patch.vertices]
    for part in region_parts(patch.faces, patch.free):
        scores = [validation_scores(V, patch.faces, part, b) for b in (2, 3, 4)]
        best = [min(v.distance for v in s.values()) / s[None, 2].distance for s in scores]
        # Better than the safe fill at every left-out hole size, not by the margin at all.
        assert MARGIN < max(best) < 1.0
        # And no candidate below its own margin at every size (a base whose fit needs
        # room: at two sizes).
        ratios = {c: [s[c].distance / s[None, 2].distance for s in scores if c in s]
                  for c in CANDIDATES if c != (None, 2)}
        for (name, _), r in ratios.items():
            below = sum(x < MARGINS.get(name, MARGIN) for x in r)
            assert below < (2 if BASES[name].needs_room else 3), (name, r)
        assert validated_fill(V, patch.faces, part) == (None, 2)
    np.testing.assert_allclose(pull(case.dented, case.F, case.region),
                               pull(case.dented, case.F, case.region, method="biharmonic"),
                               rtol=0, atol=1e-13)


def candidate_fill(V, F, part, base, order):
    """One candidate of the validated default: the k-harmonic fill, plain or over a base."""
    fill = PolyharmonicFill(V, F, part, order)
    if base is None:
        return fill(V)
    B = BASES[base](V, F, part, 3)(V)
    X = V.copy()
    X[part] = (B + fill(V - B))[part]
    return X


def candidate_errors(case, base_names):
    """Per region part of ``case``: its patch, the part, and each candidate's RMS error."""
    patch = DentPatch(case.dented, case.F, case.region)
    V = patch.V[patch.vertices]
    for part in region_parts(patch.faces, patch.free):
        errors = {}
        for base in (None,) + base_names:
            for order in (2, 3):
                if base and not BASES[base](V, patch.faces, part, 3).applies:
                    continue
                X = patch.V.copy()
                X[patch.vertices] = candidate_fill(V, patch.faces, part, base, order)
                errors[base, order] = np.sqrt(np.mean(case.distance(X[patch.vertices[part]]) ** 2))
        yield patch, V, part, errors


def test_rim_validation_picks_the_candidate_with_the_smallest_error_on_a_skinned_elbow():
    case = elbow(scale=0.5)
    ((patch, V, part, errors),) = candidate_errors(case, ("cubic", "loft"))
    errors = {c: e for c, e in errors.items() if c in CANDIDATES}
    assert validated_fill(V, patch.faces, part) == min(errors, key=errors.get) == ("loft", 2)
    assert errors[None, 2] > 10 * errors["loft", 2]


def test_default_beats_every_baseline_on_a_skinned_elbow_without_widening_it():
    case = elbow(scale=0.5)
    ladders = {"biharmonic": [1, 2], "laplacian": [1, 5, 20], "taubin": [1, 5, 20, 100, 200],
               "flow": [1, 3]}
    X = pull(case.dented, case.F, case.region)
    default = rms(case, X)
    baselines = {m: best_rms(case, m, ladder) for m, ladder in ladders.items()}
    assert default < 0.5 * rms(case, case.dented)
    assert all(default < 0.6 * value for value in baselines.values()), (default, baselines)
    assert default < 0.5 * baselines["biharmonic"]
    assert width(case, X) < 1.0


def test_a_fine_elbow_takes_the_loft_though_its_fit_on_two_rings_misses_the_margin():
    # At 8,208 vertices two rings are a thin sliver of the limb, and the loft fitted on
    # them (the smallest left-out hole) validates above the margin; the pull's own fit,
    # on three rings, is the one validated at the larger holes.
    case = elbow(scale=1.5, degrees=60.0, seed=2)
    patch = DentPatch(case.dented, case.F, case.region)
    V, (part,) = patch.V[patch.vertices], region_parts(patch.faces, patch.free)
    ratios = [s["loft", 2].distance / s[None, 2].distance
              for s in (validation_scores(V, patch.faces, part, b) for b in (2, 3, 4))]
    assert ratios[0] > MARGIN > max(ratios[1:])
    assert validated_fill(V, patch.faces, part) == ("loft", 2)
    X = pull(case.dented, case.F, case.region)
    assert rms(case, X) < 0.1 * rms(case, pull(case.dented, case.F, case.region,
                                                method="biharmonic"))
    assert width(case, X) < 1.0


def test_a_band_squeezed_around_a_limb_is_made_round_again():
    truth, dented, F, region = squeezed_limb()
    depth = np.linalg.norm(dented - truth, axis=1).max()
    X = pull(dented, F, region)
    patch = DentPatch(dented, F, region)
    assert validated_fill(patch.V[patch.vertices], patch.faces, patch.free)[0] == "loft"
    assert np.linalg.norm(X - truth, axis=1).max() < 0.05 * depth
    fill = pull(dented, F, region, method="biharmonic")
    assert np.linalg.norm(fill - truth, axis=1).max() > 0.5 * depth


def test_soft_weights_on_a_band_scale_how_far_each_vertex_moves():
    _, dented, F, region = squeezed_limb()
    weights = np.where(region, 0.5, 0.0)
    hard = pull(dented, F, region)
    np.testing.assert_allclose(pull(dented, F, weights) - dented, 0.5 * (hard - dented),
                               atol=1e-12)


def test_the_band_fill_follows_the_limb_when_it_moves_rigidly():
    # An animated shot factors the fill on its first frame and refits the loft per frame.
    _, dented, F, region = squeezed_limb()
    patch = DentPatch(dented, F, region)
    V = patch.V[patch.vertices]
    fill = ValidatedFill(V, patch.faces, patch.free)
    turn = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    moved = V @ turn.T + [1.0, 2.0, -0.5]
    np.testing.assert_allclose(fill(moved), fill(V) @ turn.T + [1.0, 2.0, -0.5], atol=1e-9)


def test_a_band_result_changes_no_more_than_its_surroundings_between_frames():
    # As ``palooza dent`` does a shot: validated and factored on the first frame; the
    # limb sways and its squeeze deepens from 30% to 60% of its radius.
    truth, dented, F, region = squeezed_limb()
    frames = [truth + [0.0, 0.02 * t, 0.0] * np.sin(truth) + (1.0 + 0.25 * t) * (dented - truth)
              for t in range(5)]
    patch = DentPatch(frames[0], F, region)
    fill = ValidatedFill(frames[0][patch.vertices], patch.faces, patch.free)
    result = [patch.blend(P, fill(P[patch.vertices])) for P in frames]
    for t in range(1, 5):
        change = np.linalg.norm(result[t] - result[t - 1], axis=1).max()
        step = np.linalg.norm(frames[t] - frames[t - 1], axis=1)
        assert change <= 1.5 * step[~region].max() < step[region].max()


def test_the_loft_is_a_candidate_only_on_a_band_around_a_limb(monkeypatch):
    trough = plane_trough(scale=0.4)
    holed = trough.region.copy()
    holed[np.argmin(np.linalg.norm(trough.dented[:, :2], axis=1))] = False
    cases = [(c.dented, c.F, c.region) for c in (neck("across", 0.4), belly(0.4))]
    cases.append((trough.dented, trough.F, holed))
    elbow_case = elbow(scale=0.5)
    patch = DentPatch(elbow_case.dented, elbow_case.F, elbow_case.region)
    assert LoftBase(patch.V[patch.vertices], patch.faces, patch.free, 3).applies
    with_loft = [pull(V, F, region) for V, F, region in cases]
    # Without the loft among the bases, patches (one with an unpainted vertex in it too)
    # get exactly what they got with it.
    monkeypatch.delitem(BASES, "loft")
    for (V, F, region), X in zip(cases, with_loft, strict=True):
        np.testing.assert_array_equal(X, pull(V, F, region))


def dented_paraboloid(n=31):
    x, y = (c.ravel() for c in np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n)))
    truth = np.c_[x, y, 0.4 * x ** 2 + 0.2 * y ** 2]
    r2 = x ** 2 + (y / 0.5) ** 2
    dented = truth - np.c_[0 * x, 0 * x, 0.1 * np.clip(1 - r2 / 0.25, 0, None) ** 3]
    idx = np.arange(n * n).reshape(n, n)
    F = np.concatenate([np.stack((idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:]), -1).reshape(-1, 3),
                        np.stack((idx[:-1, :-1], idx[1:, 1:], idx[1:, :-1]), -1).reshape(-1, 3)])
    return truth, dented, F, r2 < 0.5


def test_default_restores_a_dented_paraboloid_exactly_where_polyharmonic_fills_cannot():
    truth, dented, F, region = dented_paraboloid()
    X = pull(dented, F, region)
    assert validated_fill(dented, F, region)[0] == "cubic"
    assert np.abs(X - truth).max() < 1e-12
    for order in (2, 3):
        assert np.abs(PolyharmonicFill(dented, F, region, order)(dented) - truth).max() > 0.01


def quad_grid(n=21):
    x, y = np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n))
    r2 = x.ravel() ** 2 + (y.ravel() / 0.5) ** 2
    V = np.c_[x.ravel(), y.ravel(), -0.1 * np.clip(1 - r2 / 0.25, 0, None) ** 3]
    idx = np.arange(n * n).reshape(n, n)
    quads = np.stack((idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]), -1).reshape(-1, 4)
    return V, quads, r2 < 0.5


def test_quads_give_the_same_result_as_their_triangles():
    V, quads, region = quad_grid()
    X = pull(V, quads, region)
    np.testing.assert_allclose(X, pull(V, triangulate(quads, V), region), atol=1e-12)
    assert np.abs(X[:, 2]).max() < 1e-12


def test_ngons_with_collinear_corners_are_pulled():
    V, quads, region = quad_grid()
    # Merge horizontal pairs of quads into hexagons with a straight middle corner.
    pairs = quads.reshape(20, 10, 2, 4)
    hexes = np.concatenate((pairs[:, :, 0, :2], pairs[:, :, 1, 1:3], pairs[:, :, 0, 2:]), -1)
    faces = [list(h) for h in hexes.reshape(-1, 6)]
    X = pull(V, faces, region)
    assert X.shape == V.shape
    assert np.abs(X[:, 2]).max() < 1e-12


def test_grid_faces_cover_the_grid_once():
    F = grid_faces(5, 4)
    assert len(F) == 2 * 4 * 3
    assert len(np.unique(np.sort(F, axis=1), axis=0)) == len(F)


def bad_input_cases():
    case = plane_trough(scale=0.2)
    V, F, n = case.dented, case.F, len(case.dented)
    nan = V.copy()
    nan[7] = np.nan
    degenerate = np.concatenate((F, [[0, 0, 1], [2, 3, 4]]))
    collinear = V.copy()
    collinear[[2, 3, 4]] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    edges, _, count = edge_table(half_edges(*face_arrays(F)), n)
    fin = np.concatenate((F, [[*edges[count == 2][len(edges) // 4], n]]))
    fin_v = np.concatenate((V, [[0.0, 0.0, 5.0]]))
    bowtie_v = np.concatenate((V, [[5.0, 5.0, 0.0], [5.0, 6.0, 0.0], [6.0, 5.0, 0.0],
                                   [6.0, 6.0, 0.0]]))
    bowtie = np.concatenate((F, [[0, n, n + 1], [0, n + 2, n + 3]]))
    return [
        ("nan", nan, F, [10], "NaN or infinite coordinates (first: 7)"),
        ("repeated corner", V, degenerate, [10], f"face {len(F)} uses vertex 0 more than once"),
        ("zero area", collinear, np.concatenate((F, [[2, 3, 4]])), [10], "degenerate faces"),
        ("edge with three faces", fin_v, fin, [10], "shared by more than two faces"),
        ("bowtie vertex", bowtie_v, bowtie, [10], "separate fans of faces (vertices 0)"),
        ("index out of range", V, F, [3, n + 4], "out of range"),
        ("empty index list", V, F, np.array([], dtype=int), "region is empty"),
        ("all-zero weights", V, F, np.zeros(n), "region is empty"),
        ("weights above one", V, F, np.full(n, 1.5), "in [0, 1]"),
        ("unknown method", V, F, [10], "unknown dent method"),
    ]


@pytest.mark.parametrize("name, V, F, region, message", bad_input_cases(),
                         ids=[c[0] for c in bad_input_cases()])
def test_bad_input_is_a_clear_one_line_error(name, V, F, region, message):
    method = "nonsense" if name == "unknown method" else DEFAULT
    with pytest.raises(PaloozaError) as info:
        pull(V, F, region, method=method)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("method", ["fair", "biharmonic", "laplacian", "taubin"])
def test_a_puller_set_up_once_gives_pull_on_each_frame(trough, method):
    frames = [trough.dented + 0.05 * t * np.sin(3.0 * trough.dented[:, [1, 2, 0]])
              for t in range(3)]
    puller = Puller(frames[0], trough.F, trough.region, method=method, iterations=FAST.get(method))
    for t, P in enumerate(frames):
        expected = pull(P, trough.F, trough.region, method=method, iterations=FAST.get(method))
        if method == "fair" and t > 0:
            # The default is validated and factored once, on the first frame.
            patch = DentPatch(P, trough.F, trough.region)
            fill = ValidatedFill(frames[0][patch.vertices], patch.faces, patch.free)
            expected = patch.blend(P, fill(P[patch.vertices]))
            assert np.abs(expected - pull(P, trough.F, trough.region)).max() > 1e-6
        np.testing.assert_array_equal(puller(P), expected)


def test_a_puller_refans_polygons_as_each_frame_needs():
    V, quads, region = quad_grid()
    frames = [V, V + np.c_[0.3 * V[:, 1] ** 2, np.zeros((len(V), 2))]]
    puller = Puller(frames[0], quads, region, method="laplacian", iterations=5)
    assert not np.array_equal(triangulate(quads, frames[0]), triangulate(quads, frames[1]))
    for P in frames:
        np.testing.assert_array_equal(puller(P), pull(P, quads, region, method="laplacian",
                                                      iterations=5))
