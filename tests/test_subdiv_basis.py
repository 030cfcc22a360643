"""The patch bases every evaluator, the end caps, the queries and the viewer share."""

from math import comb

import numpy as np
import pytest

from palooza.subdiv.basis import (
    BEZIER_TO_BSPLINE,
    BEZIER_TO_POWER,
    BSPLINE_TO_BEZIER,
    BSPLINE_TO_POWER,
    GREGORY_BEZIER_SLOTS,
    POWER_TO_BEZIER,
    bernstein_product_weights,
    bezier_basis,
    bspline_basis,
    evaluate_power,
    gregory_weights,
    patch_weights,
    power_basis,
    power_coefficients,
    power_to_bezier,
)

T = np.linspace(0.0, 1.0, 11)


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


@pytest.mark.parametrize("basis", [bspline_basis, bezier_basis])
def test_span_derivatives_up_to_second_order_match_finite_differences(basis):
    h = 1e-6
    w, dw, d2w = basis(T, order=2)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(d2w.sum(axis=1), 0.0, atol=1e-14)
    np.testing.assert_allclose(dw, (basis(T + h)[0] - basis(T - h)[0]) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(d2w, (basis(T + h)[1] - basis(T - h)[1]) / (2 * h), atol=1e-8)
    assert len(basis(T)) == 2 and len(basis(T, order=0)) == 1


def test_power_basis_rows_are_the_monomials_and_their_derivatives():
    rows = power_basis(T, 2)
    np.testing.assert_allclose(rows[:, 0], T[:, None] ** np.arange(4), atol=1e-15)
    # Equal up to rounding: numpy's integer powers may round differently from the basis's
    # products in the last bit (numpy 2.4.6: 1.9200000000000004 against 1.92).
    np.testing.assert_allclose(rows[:, 1], np.arange(4) * T[:, None] ** [0, 0, 1, 2], atol=1e-14)
    np.testing.assert_allclose(rows[:, 2], [0, 0, 2, 0] + np.outer(T, [0, 0, 0, 6]), atol=1e-14)


def test_conversion_matrices_describe_the_same_span_in_each_basis():
    p = np.random.default_rng(0).normal(size=(4, 3))  # B-spline control points of a span
    bspline = bspline_basis(T, order=2)
    bezier = bezier_basis(T, order=2)
    power = power_basis(T, 2)
    for d in range(3):
        expected = bspline[d] @ p
        np.testing.assert_allclose(bezier[d] @ (BSPLINE_TO_BEZIER @ p), expected, atol=1e-13)
        np.testing.assert_allclose(power[:, d] @ (BSPLINE_TO_POWER @ p), expected, atol=1e-13)
        q = BSPLINE_TO_BEZIER @ p
        np.testing.assert_allclose(power[:, d] @ (BEZIER_TO_POWER @ q), bezier[d] @ q,
                                   atol=1e-13)
    np.testing.assert_allclose(BEZIER_TO_BSPLINE @ BSPLINE_TO_BEZIER, np.eye(4), atol=1e-14)
    np.testing.assert_allclose(POWER_TO_BEZIER @ BEZIER_TO_POWER, np.eye(4), atol=1e-14)


def test_power_to_bezier_gives_the_bezier_points_of_a_piece_of_the_span():
    coeffs = np.random.default_rng(1).normal(size=(4, 3))  # power coefficients
    x0, h = 0.25, 0.5
    piece = power_to_bezier(x0, h) @ coeffs
    np.testing.assert_allclose(bezier_basis(T)[0] @ piece,
                               power_basis(x0 + h * T, 0)[:, 0] @ coeffs, atol=1e-13)
    np.testing.assert_allclose(power_to_bezier(0.0, 1.0), POWER_TO_BEZIER, atol=0)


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


def test_patch_second_derivatives_match_finite_differences_of_the_first():
    s, t, h = np.array([0.3, 0.9]), np.array([0.7, 0.05]), 1e-6
    _, _, _, wss, wst, wtt = patch_weights(s, t, order=2)
    np.testing.assert_allclose(wss, (patch_weights(s + h, t)[1] - patch_weights(s - h, t)[1])
                               / (2 * h), atol=1e-8)
    np.testing.assert_allclose(wst, (patch_weights(s, t + h)[1] - patch_weights(s, t - h)[1])
                               / (2 * h), atol=1e-8)
    np.testing.assert_allclose(wtt, (patch_weights(s, t + h)[2] - patch_weights(s, t - h)[2])
                               / (2 * h), atol=1e-8)


def test_power_form_evaluates_the_b_spline_patch_with_its_derivatives():
    rng = np.random.default_rng(2)
    points = rng.normal(size=(5, 16, 3))
    s, t = rng.uniform(size=5), rng.uniform(size=5)
    power = evaluate_power(power_coefficients(points), s, t, order=2)
    weights = patch_weights(s, t, order=2)
    assert len(power) == len(weights) == 6
    for value, w in zip(power, weights, strict=True):
        np.testing.assert_allclose(value, np.einsum("nk,nkc->nc", w, points), atol=1e-12)


def test_gregory_patch_with_equal_face_points_is_the_bicubic_bezier_patch():
    rng = np.random.default_rng(3)
    net = rng.normal(size=(16, 3))  # a Bezier net, point 4 j + i
    gregory = np.zeros((20, 3))
    for k, slots in enumerate(GREGORY_BEZIER_SLOTS):
        gregory[5 * k: 5 * k + 3] = net[list(slots[:3])]
        gregory[5 * k + 3] = gregory[5 * k + 4] = net[slots[3]]
    s, t = rng.uniform(size=20), rng.uniform(size=20)
    (bs, dbs), (bt, dbt) = bezier_basis(s), bezier_basis(t)
    grid = [np.einsum("ni,nj->nji", a, b).reshape(-1, 16) for a, b in
            ((bs, bt), (dbs, bt), (bs, dbt))]
    for w, expected in zip(gregory_weights(s, t), grid, strict=True):
        np.testing.assert_allclose(w @ gregory, expected @ net, atol=1e-13)


def test_gregory_face_points_blend_rationally_toward_their_own_edges():
    # Corner 0: Fp (on its Ep edge, t = 0) weighs s / (s + t) of the interior point.
    s, t = np.array([0.1, 0.2, 0.5]), np.array([0.3, 0.01, 0.5])
    w = gregory_weights(s, t)[0]
    np.testing.assert_allclose(w[:, 3] / (w[:, 3] + w[:, 4]), s / (s + t), rtol=1e-14)
    np.testing.assert_allclose(gregory_weights(T, T[::-1])[0].sum(axis=1), 1.0, atol=1e-15)


def test_bernstein_product_weights_expand_a_product_of_two_bernstein_polynomials():
    t = np.linspace(0.0, 1.0, 9)

    def bernstein(n, t):
        return np.stack([comb(n, i) * t**i * (1 - t) ** (n - i) for i in range(n + 1)], -1)

    w = bernstein_product_weights(2, 3)
    product = bernstein(2, t)[:, :, None] * bernstein(3, t)[:, None, :]
    np.testing.assert_allclose(np.einsum("kab,nk->nab", w, bernstein(5, t)), product,
                               atol=1e-15)
