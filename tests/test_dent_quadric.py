"""The quadric base (a Hermite fit of an implicit quadric to the rings around a region):
exact on quadrics whatever the tessellation (the ellipsoid's tests are in
test_dent_family.py)."""

import numpy as np
from conftest import assert_follows_rigid_motion, dented_sphere_patch

from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.dent.quadric import QuadricBase


def radial_error(X, free):
    return np.sqrt(np.mean((np.linalg.norm(X[free], axis=1) - 1.0) ** 2))


def test_a_pit_in_a_jittered_sphere_comes_back_round():
    # Jittered: the cotangent Laplacian's curvature is noise, the points are not.
    truth, dented, F, free = dented_sphere_patch(jitter=0.3)
    base = QuadricBase(dented, F, free, 3)
    assert base.applies
    quadric = radial_error(base(dented), free)
    biharmonic = radial_error(PolyharmonicFill(dented, F, free, 2)(dented), free)
    assert quadric < 0.2 * biharmonic < 0.05 * radial_error(dented, free), (quadric, biharmonic)


def test_a_plane_stays_exactly_flat():
    truth, dented, F, free = dented_sphere_patch(jitter=0.3)
    flat = dented * [1.0, 1.0, 0.0]
    flat[free, 2] = -0.05 * np.exp(-np.sum(flat[free, :2] ** 2, axis=1) / 0.01)
    X = QuadricBase(flat, F, free, 3)(flat)
    assert np.abs(X[:, 2]).max() < 1e-12


def test_the_base_set_up_on_one_frame_follows_the_surface_moved_rigidly():
    truth, dented, F, free = dented_sphere_patch(jitter=0.3)
    base = QuadricBase(dented, F, free, 3)
    assert_follows_rigid_motion(base, dented)


def test_the_set_up_frames_projection_is_kept_only_for_that_frame():
    # The projection of the set-up frame is kept for the selection's next call; the
    # frame's array changed in place afterwards is another frame.
    truth, dented, F, free = dented_sphere_patch(jitter=0.3)
    V = dented.copy()
    base = QuadricBase(V, F, free, 3)
    kept = base(V)
    np.testing.assert_array_equal(kept, QuadricBase(dented, F, free, 3)(dented))
    kept[free] = 0.0  # the caller's copy
    V += [0.5, 0.0, 0.0]
    np.testing.assert_allclose(base(V), base(dented) + [0.5, 0.0, 0.0], rtol=0, atol=1e-12)
    assert np.abs(base(dented)[free]).min() > 0.0
