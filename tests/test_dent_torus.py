"""The torus base (an axis from the normal lines, a meridian circle, then a geometric
least-squares fit to the rings around a region): exact on tori, a bent tube's bend,
whatever the tessellation."""

import numpy as np
from conftest import assert_follows_rigid_motion, dented_sphere_patch, dented_torus

from palooza.dent import pull
from palooza.dent.fairing import validated_fill
from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.dent.quadric import QuadricBase
from palooza.dent.torus import TorusBase, fit_torus, nearest_on_torus, torus_distances


def rms(X, truth, region):
    return np.sqrt(np.mean(np.sum((X - truth)[region] ** 2, axis=1)))


def test_the_fit_finds_the_torus_from_a_patch_of_it_and_noisy_normals():
    rng = np.random.default_rng(1)
    u, w = rng.uniform(-0.8, 0.8, 300), rng.uniform(-0.5, 0.5, 300)
    axis = np.array([0.36, 0.48, 0.8])
    e1 = np.cross(axis, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    radial = np.cos(w)[:, None] * e1 + np.sin(w)[:, None] * e2
    N = np.cos(u)[:, None] * radial + np.sin(u)[:, None] * axis
    centre = np.array([0.2, -0.1, 0.3])
    P = centre + 1.3 * radial + 0.45 * N
    noisy = N + rng.normal(scale=0.1, size=N.shape)
    c, a, R, r = fit_torus(P, noisy / np.linalg.norm(noisy, axis=1, keepdims=True))
    assert abs(abs(a @ axis) - 1) < 1e-9 and abs(R - 1.3) < 1e-8 and abs(r - 0.45) < 1e-8
    np.testing.assert_allclose(c, centre, atol=1e-8)
    assert np.abs(torus_distances(P, c, a, R, r)).max() < 1e-9


def test_the_nearest_point_undoes_a_press_along_the_normal():
    centre, axis = np.zeros(3), np.array([0.0, 0.0, 1.0])
    angles = np.linspace(0.1, 6.0, 25)
    N = np.c_[np.cos(angles) * np.cos(2 * angles), np.cos(angles) * np.sin(2 * angles),
              np.sin(angles)]
    S = np.c_[np.cos(2 * angles), np.sin(2 * angles), 0 * angles] + 0.4 * N
    pressed = S - 0.3 * N  # in by less than the tube's radius
    np.testing.assert_allclose(nearest_on_torus(pressed, centre, axis, 1.0, 0.4), S,
                               atol=1e-12)


def test_a_pit_in_a_jittered_torus_comes_back_exactly():
    # Jittered: the cotangent Laplacian's curvature is noise; a torus is no quadric.
    truth, dented, F, region = dented_torus(jitter=0.3)
    base = TorusBase(dented, F, region, 3)
    assert base.applies
    biharmonic = rms(PolyharmonicFill(dented, F, region, 2)(dented), truth, region)
    quadric = rms(QuadricBase(dented, F, region, 3)(dented), truth, region)
    assert rms(base(dented), truth, region) < 1e-9 * biharmonic < 1e-9 * quadric


def test_the_base_set_up_on_one_frame_follows_the_surface_moved_rigidly():
    truth, dented, F, region = dented_torus(jitter=0.3)
    assert_follows_rigid_motion(TorusBase(dented, F, region, 3), dented)


def test_a_frame_bent_further_is_refitted_from_the_set_up_torus():
    # The limb bends further (the torus's major radius from 1 to 0.7) and turns: the
    # set-up fit, turned with the rings, starts the frame's fit, which finds its torus.
    truth, dented, F, region = dented_torus(jitter=0.3)
    base = TorusBase(dented, F, region, 3)
    bent, bent_dented = dented_torus(jitter=0.3, major=0.7)[:2]
    turn = np.linalg.qr(np.random.default_rng(4).normal(size=(3, 3)))[0]
    X = base(bent_dented @ turn.T + 0.5)
    assert rms(X, bent @ turn.T + 0.5, region) < 1e-12


def test_rings_on_a_cylinder_are_no_torus():
    # A cylinder is a torus of infinite radius (and the quadric's): the fit goes past
    # the bound on the radii.
    u, z = (c.ravel() for c in np.meshgrid(np.linspace(-1, 1, 30), np.linspace(-1, 1, 30)))
    P = np.c_[0.4 * np.cos(u), 0.4 * np.sin(u), z]
    assert fit_torus(P, np.c_[np.cos(u), np.sin(u), 0 * u]) is None


def test_the_default_picks_the_torus_on_a_jittered_torus():
    truth, dented, F, region = dented_torus(jitter=0.3)
    assert validated_fill(dented, F, region)[0] == "torus"
    default, biharmonic = pull(dented, F, region), pull(dented, F, region, method="biharmonic")
    assert rms(default, truth, region) < 1e-6 * rms(biharmonic, truth, region)


def test_on_a_jittered_sphere_the_torus_fitted_to_the_points_beats_the_quadric():
    # A sphere is a torus with R = 0; the torus is fitted to the points alone, where the
    # quadric's Hermite fit reads the mesh's vertex normals, which jitter makes noisy.
    truth, dented, F, free = dented_sphere_patch(jitter=0.3, compact=True)
    assert validated_fill(dented, F, free)[0] == "torus"

    def off_sphere(X):
        return np.sqrt(np.mean((np.linalg.norm(X[free], axis=1) - 1.0) ** 2))
    quadric = off_sphere(QuadricBase(dented, F, free, 3)(dented))
    assert off_sphere(pull(dented, F, free)) < 1e-6 * quadric < 1e-6 * off_sphere(
        pull(dented, F, free, method="biharmonic"))
