"""The curvature fill (Schneider & Kobbelt 2001): exact where the mean curvature is constant."""

import numpy as np
import pytest
from conftest import assert_follows_rigid_motion, dented_sphere_patch, dented_torus
from dent_cases import grid_faces

from palooza.dent import pull
from palooza.dent.curvature import CurvatureBase
from palooza.dent.fairing import MARGIN, MARGINS, _wins, validated_fill, validation_scores
from palooza.dent.polyharmonic import PolyharmonicFill


def radial_error(X, free):
    return np.sqrt(np.mean((np.linalg.norm(X[free], axis=1) - 1.0) ** 2))


def test_a_pit_in_a_sphere_is_filled_round_where_the_biharmonic_fill_flattens_it():
    truth, dented, F, free = dented_sphere_patch()
    base = CurvatureBase(dented, F, free, 3)
    assert base.applies
    curvature = radial_error(base(dented), free)
    biharmonic = radial_error(PolyharmonicFill(dented, F, free, 2)(dented), free)
    dent = radial_error(dented, free)
    assert curvature < 0.25 * biharmonic < 0.05 * dent, (curvature, biharmonic, dent)


def test_only_the_region_moves():
    truth, dented, F, free = dented_sphere_patch()
    X = CurvatureBase(dented, F, free, 3)(dented)
    np.testing.assert_array_equal(X[~free], dented[~free])
    assert np.abs(X[free] - dented[free]).max() > 0.01


def test_a_plane_stays_exactly_flat():
    truth, dented, F, free = dented_sphere_patch()
    flat = dented * [1.0, 1.0, 0.0]
    flat[free, 2] = -0.05 * np.exp(-np.sum(flat[free, :2] ** 2, axis=1) / 0.01)
    X = CurvatureBase(flat, F, free, 3)(flat)
    assert np.abs(X[:, 2]).max() < 1e-12


def test_the_fill_set_up_on_one_frame_follows_the_surface_moved_rigidly():
    truth, dented, F, free = dented_sphere_patch()
    base = CurvatureBase(dented, F, free, 3)
    assert_follows_rigid_motion(base, dented)


@pytest.mark.parametrize("band", [1, 2])
def test_too_few_rings_to_fit_the_curvature_on_is_no_candidate(band):
    truth, dented, F, _ = dented_sphere_patch(n=9)
    free = np.zeros(len(dented), dtype=bool)
    free[np.flatnonzero(np.linalg.norm(dented[:, :2], axis=1) < 0.9)] = True
    assert not CurvatureBase(dented, F, free, band).applies


def test_no_candidate_where_the_curvature_read_around_the_region_is_noise():
    # Jittered vertices: the cotangent Laplacian's pointwise mean curvature is noise.
    truth, dented, F, free = dented_sphere_patch()
    rng = np.random.default_rng(3)
    step = 1.74 / 40
    jitter = rng.uniform(-0.3 * step, 0.3 * step, (len(truth), 3))
    moved = dented + jitter - np.sum(jitter * truth, axis=1, keepdims=True) * truth
    assert CurvatureBase(dented, F, free, 3).applies
    assert not CurvatureBase(moved, F, free, 3).applies


def test_a_dented_cylinder_is_filled_round_where_the_biharmonic_fill_flattens_it():
    n = 41
    angle, z = np.meshgrid(np.linspace(-1.3, 1.3, n), np.linspace(-1.3, 1.3, n))
    truth = np.stack((np.sin(angle), z, np.cos(angle)), axis=-1).reshape(-1, 3)
    r2 = (angle ** 2 + z ** 2).ravel() / 0.25 ** 2
    outward = truth * [1.0, 0.0, 1.0]
    pit = np.clip(1.0 - r2 / 4.0, 0.0, None) ** 3  # compact: nothing of it outside the region
    dented, F, free = truth - 0.08 * pit[:, None] * outward, grid_faces(n, n), r2 < 6.0

    def error(X):
        return np.sqrt(np.mean((np.hypot(X[free, 0], X[free, 2]) - 1.0) ** 2))

    # The curvature around the region is constant: so is the fit, with no terms to spare.
    base = CurvatureBase(dented, F, free, 3)
    assert base.terms == 1
    curvature, biharmonic = error(base(dented)), error(pull(dented, F, free, method="biharmonic"))
    assert curvature < 0.1 * biharmonic < 0.05 * error(dented)
    # A cylinder is a quadric, which the quadric base fits exactly: the default picks it.
    assert validated_fill(dented, F, free)[0] == "quadric"
    assert error(pull(dented, F, free)) < 0.5 * curvature


def test_on_a_torus_the_curvature_fills_score_grows_with_the_hole():
    # Carried across a larger left-out hole (the region and up to four rings), the
    # rings' curvature is extrapolated farther than across the region itself: on a
    # torus the scores grow from 0.53 to 0.79 of the safe fill's while the fill of the
    # region itself ends under half the biharmonic error. So the curvature fill needs to
    # win at two sizes only; with its margin of 0.6 it wins at one here (the torus base
    # wins instead: see test_dent_torus.py).
    truth, dented, F, region = dented_torus()
    scores = [validation_scores(dented, F, region, b) for b in (2, 3, 4)]
    ratios = [s["curvature", 0].distance / s[None, 2].distance for s in scores]
    along = [s["curvature", 0].along / s[None, 2].along for s in scores]
    assert ratios[0] < MARGINS["curvature"] < ratios[1] < ratios[2]
    assert not _wins(("curvature", 0), ratios, along, MARGIN, 3)

    def error(X):
        return np.sqrt(np.mean(np.sum((X - truth)[region] ** 2, axis=1)))
    curvature = CurvatureBase(dented, F, region, 3)(dented)
    assert error(curvature) < 0.5 * error(pull(dented, F, region, method="biharmonic"))
