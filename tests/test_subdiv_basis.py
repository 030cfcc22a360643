"""The shared B-spline patch basis: the weights every evaluator and the viewer use."""

import numpy as np

from palooza.subdiv.basis import bspline_basis, patch_weights


def test_basis_is_a_partition_of_unity_with_zero_sum_derivatives():
    w, dw = bspline_basis(np.linspace(0.0, 1.0, 11))
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(dw.sum(axis=1), 0.0, atol=1e-15)


def test_basis_reproduces_linear_functions():
    # Control points at -1, 0, 1, 2 along a line give the parameter itself.
    t = np.linspace(0.0, 1.0, 7)
    w, dw = bspline_basis(t)
    np.testing.assert_allclose(w @ np.array([-1.0, 0.0, 1.0, 2.0]), t, atol=1e-15)
    np.testing.assert_allclose(dw @ np.array([-1.0, 0.0, 1.0, 2.0]), 1.0, atol=1e-15)


def test_patch_derivatives_match_finite_differences():
    rng = np.random.default_rng(0)
    cv = rng.normal(size=(16, 3))
    s, t, h = np.array([0.3]), np.array([0.7]), 1e-6
    w, ws, wt = patch_weights(s, t)
    fd_s = (patch_weights(s + h, t)[0] - patch_weights(s - h, t)[0]) @ cv / (2 * h)
    fd_t = (patch_weights(s, t + h)[0] - patch_weights(s, t - h)[0]) @ cv / (2 * h)
    np.testing.assert_allclose(ws @ cv, fd_s, atol=1e-8)
    np.testing.assert_allclose(wt @ cv, fd_t, atol=1e-8)
    assert w.shape == (1, 16)
