"""The rolling solver: rolling without slipping, switching, scrubbing."""

import numpy as np
import pytest

from palooza import PaloozaError
from palooza.geometry import quaternion as quat
from palooza.rolling import Roller, compose, roll

UP = np.array([0.0, 1.0, 0.0])


def straight(n=50, step=0.1, direction=(1.0, 0.0, 0.0)):
    d = np.asarray(direction) / np.linalg.norm(direction)
    return np.arange(n)[:, None] * step * d + np.array([0.0, 1.0, 0.0])


def test_straight_roll_angle_is_distance_over_radius_exactly():
    p = straight(40, 0.1)
    q = roll(p, radius=0.5)
    np.testing.assert_allclose(quat.angle(q[:16]), np.arange(16) * 0.1 / 0.5, rtol=1e-12)
    axis = q[1:16, 1:] / np.linalg.norm(q[1:16, 1:], axis=1)[:, None]
    np.testing.assert_allclose(axis, np.tile([0.0, 0.0, -1.0], (15, 1)), atol=1e-12)


def test_top_of_ball_moves_forward_and_contact_point_is_at_rest():
    p = straight(2, 0.01)
    q = roll(p, radius=1.0)
    top = quat.rotate(q[1], UP)
    bottom = quat.rotate(q[1], -UP)
    assert top[0] > 0.0
    # The contact point's world velocity is zero: centre motion cancels the spin.
    assert abs(bottom[0] + 0.01) < abs(top[0] - 0.01) * 1e-3 + 1e-6


def test_circle_converges_to_analytic_rolling():
    radius, big = 0.3, 2.0
    errors = []
    for n in (50, 200, 800):
        t = np.linspace(0.0, 2 * np.pi, n + 1)
        p = np.stack((big * np.cos(t), np.full_like(t, radius), big * np.sin(t)), axis=1)
        q = roll(p, radius)
        # Continuous rolling: w = n x v / r = k (cos t, 0, sin t), k = t' big / radius.
        # Writing Q = Ry(-t) A gives A a constant angular velocity (k, t', 0), so after
        # one lap Q = exp(2 pi (big / radius, 1, 0)) (Ry(-2 pi) is the identity rotation).
        w = np.array([big / radius, 1.0, 0.0])
        exact = quat.from_axis_angle(w / np.linalg.norm(w), 2 * np.pi * np.linalg.norm(w))
        errors.append(quat.angle(quat.multiply(q[-1], quat.conjugate(exact))))
    assert errors[0] > 3.5 * errors[1] > 14.0 * errors[2]
    assert errors[2] < 1e-2


def test_vertical_motion_does_not_rotate():
    p = np.stack((np.zeros(20), np.abs(np.sin(np.linspace(0, 6, 20))), np.zeros(20)), axis=1)
    q = roll(p, 0.5)
    np.testing.assert_allclose(q, np.tile(quat.IDENTITY, (20, 1)), atol=1e-15)


def test_zero_motion_frames_give_no_nan():
    p = np.repeat(straight(5), 3, axis=0)
    q = roll(p, 0.5)
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)


def test_disabled_steps_hold_and_resume_without_pop():
    p = straight(30, 0.1)
    enabled = np.ones(30, dtype=bool)
    enabled[10:20] = False
    q = roll(p, 0.5, enabled=enabled)
    held = q[9]
    for i in range(10, 20):
        np.testing.assert_allclose(q[i], held, atol=1e-15)
    step = quat.multiply(q[20], quat.conjugate(q[19]))
    assert quat.angle(step) == pytest.approx(0.1 / 0.5, rel=1e-12)


def test_animated_radius_integrates_each_step_with_its_own_radius():
    p = straight(11, 0.1)
    r = np.linspace(0.5, 1.0, 11)
    q = roll(p, r)
    expected = np.sum(0.1 / r[1:])
    assert quat.angle(q[-1]) == pytest.approx(expected, rel=1e-12)


def test_air_time_adds_no_rolling():
    p = straight(10, 0.1)
    contact = np.ones(10, dtype=bool)
    contact[3:6] = False
    q = roll(p, 0.5, contact=contact)
    assert quat.angle(q[-1]) == pytest.approx(6 * 0.1 / 0.5, rel=1e-12)


def test_sloped_ground_uses_the_normal():
    n = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
    down_slope = np.array([0.0, -1.0, 1.0]) / np.sqrt(2.0)
    p = np.arange(10)[:, None] * 0.1 * down_slope
    q = roll(p, 0.5, normals=n)
    assert quat.angle(q[-1]) == pytest.approx(9 * 0.1 / 0.5, rel=1e-12)
    top = quat.rotate(q[1], n)
    assert np.dot(top - n, down_slope) > 0.0


def test_start_orientation_is_frame_zero():
    start = quat.from_axis_angle(np.array([1.0, 0.0, 0.0]), 0.7)
    q = roll(straight(5), 0.5, start=start)
    np.testing.assert_allclose(q[0], start, atol=1e-15)


def test_custom_layer_composes_without_changing_the_procedural_result():
    p = straight(20)
    q = roll(p, 0.5)
    custom = quat.from_axis_angle(np.tile(UP, (20, 1)), np.linspace(0, 1, 20))
    local = compose(q, custom, space="local")
    np.testing.assert_allclose(quat.multiply(q, custom), local, atol=1e-12)
    np.testing.assert_allclose(roll(p, 0.5), q)
    with pytest.raises(PaloozaError):
        compose(q, custom, space="object")


@pytest.mark.parametrize("n", [1, 7, 1024, 3000])
def test_roller_equals_batch_exactly_after_edits(n):
    rng = np.random.default_rng(n)
    p = np.cumsum(rng.normal(size=(n, 3)) * [0.1, 0.01, 0.1], axis=0)
    enabled = rng.random(n) > 0.2
    roller = Roller(p, 0.4, enabled=enabled)
    np.testing.assert_array_equal(roller.orientations(), roll(p, 0.4, enabled=enabled))
    for k in sorted(rng.integers(0, n, size=4)):
        p[k:] += rng.normal(size=(n - k, 3)) * 0.05
        roller.edit(k, p[k:])
        expected = roll(p, 0.4, enabled=enabled)
        np.testing.assert_array_equal(roller.orientations(), expected)
        i = int(rng.integers(0, n))
        np.testing.assert_array_equal(roller.orientation(i), expected[i])


def test_roller_edit_of_flags_and_radius_matches_batch():
    p = straight(2100, 0.01)
    roller = Roller(p, 0.5)
    enabled = np.ones(2100, dtype=bool)
    enabled[1500:1600] = False
    r = np.full(2100, 0.5)
    r[1200:] = 0.7
    roller.edit(1200, p[1200:], radius=r[1200:], enabled=enabled[1200:])
    np.testing.assert_array_equal(roller.orientations(), roll(p, r, enabled=enabled))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"positions": np.full((3, 3), np.nan), "radius": 1.0}, "not finite"),
        ({"positions": np.zeros((3, 2)), "radius": 1.0}, "shape"),
        ({"positions": np.zeros((3, 3)), "radius": 0.0}, "positive"),
        ({"positions": np.zeros((3, 3)), "radius": -1.0}, "positive"),
        ({"positions": np.zeros((3, 3)), "radius": np.inf}, "positive"),
        ({"positions": np.zeros((3, 3)), "radius": 1.0, "enabled": [True]}, "enabled"),
        ({"positions": np.zeros((3, 3)), "radius": 1.0, "normals": [0, 0, 0]}, "normals"),
        ({"positions": np.zeros((3, 3)), "radius": 1.0, "start": [0, 0, 0, 0]}, "start"),
    ],
)
def test_bad_input_is_a_clear_error(kwargs, message):
    with pytest.raises(PaloozaError, match=message):
        roll(**kwargs)


def test_batch_equals_sequential_world_space_composition_over_many_blocks():
    rng = np.random.default_rng(3)
    n = 2500
    p = np.cumsum(rng.normal(size=(n, 3)) * 0.05, axis=0)
    normals = rng.normal(size=(n, 3)) * 0.1 + UP
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    q = roll(p, 0.3, normals=normals)
    expected = quat.IDENTITY
    for i in range(1, n):
        d = p[i] - p[i - 1]
        t = d - np.dot(d, normals[i]) * normals[i]
        axis = np.cross(normals[i], t)
        step = quat.from_axis_angle(axis / np.linalg.norm(axis), np.linalg.norm(t) / 0.3)
        expected = quat.normalize(quat.multiply(step, expected))
    assert quat.angle(quat.multiply(q[-1], quat.conjugate(expected))) < 1e-9


def test_roller_edit_of_normals_and_contact_matches_batch():
    p = straight(1500, 0.01)
    roller = Roller(p, 0.5, normals=(0.0, 2.0, 0.0))
    normals = np.tile([0.0, 1.0, 0.0], (1500, 1))
    normals[900:] = [0.0, 1.0, 0.3]
    contact = np.ones(1500, dtype=bool)
    contact[1000:1100] = False
    roller.edit(900, p[900:], normals=normals[900:], contact=contact[900:])
    np.testing.assert_array_equal(roller.orientations(),
                                  roll(p, 0.5, normals=normals, contact=contact))
    with pytest.raises(PaloozaError, match="needs 600 positions"):
        roller.edit(900, p[:10])
    with pytest.raises(PaloozaError, match="outside"):
        roller.edit(1500, p[:1])
