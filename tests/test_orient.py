"""Auto-orientation along a path: facing the motion, upright on the ground, never flipping."""

import numpy as np
import pytest

from palooza import PaloozaError
from palooza.geometry import quaternion as quat
from palooza.orient import aim

UP = np.array([0.0, 1.0, 0.0])
FWD = np.array([0.0, 0.0, 1.0])


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def chords(p):
    """Expected heading: the step from the previous frame (frame 0: the first step)."""
    d = np.diff(p, axis=0)
    return unit(np.vstack((d[:1], d)))


def circle(n=120, radius=3.0, turns=1.0):
    t = np.linspace(0.0, 2 * np.pi * turns, n)
    return np.stack((radius * np.cos(t), np.zeros(n), radius * np.sin(t)), axis=1)


def figure_eight(n=200, size=4.0):
    t = np.linspace(0.0, 2 * np.pi, n)
    return np.stack((size * np.sin(t), np.zeros(n), size * np.sin(t) * np.cos(t)), axis=1)


def step_angles(q):
    return quat.angle(quat.multiply(q[1:], quat.conjugate(q[:-1])))


def test_straight_path_faces_its_direction_with_constant_pose():
    direction = unit(np.array([1.0, 0.0, 2.0]))
    p = np.arange(30)[:, None] * 0.1 * direction
    q = aim(p, normals=UP)
    np.testing.assert_allclose(quat.rotate(q, FWD), np.tile(direction, (30, 1)), atol=1e-12)
    np.testing.assert_allclose(quat.rotate(q, UP), np.tile(UP, (30, 1)), atol=1e-12)
    np.testing.assert_allclose(q, np.tile(q[0], (30, 1)), atol=1e-12)


@pytest.mark.parametrize("path", [circle(), figure_eight()], ids=["circle", "figure-eight"])
def test_forward_follows_the_velocity_and_up_is_the_normal(path):
    q = aim(path, normals=UP)
    np.testing.assert_allclose(quat.rotate(q, FWD), chords(path), atol=1e-12)
    np.testing.assert_allclose(quat.rotate(q, UP), np.tile(UP, (len(path), 1)), atol=1e-12)


def test_circle_heading_is_the_analytic_tangent_to_first_order():
    errors = []
    for n in (100, 400):
        p = circle(n)
        q = aim(p, normals=UP)
        t = np.linspace(0.0, 2 * np.pi, n)
        tangent = np.stack((-np.sin(t), np.zeros(n), np.cos(t)), axis=1)
        errors.append(np.abs(quat.rotate(q[1:], FWD) - tangent[1:]).max())
    # The backward difference lags half a step: the error falls 4x with 4x the frames.
    assert 3.5 < errors[0] / errors[1] < 4.5


@pytest.mark.parametrize("path", [circle(), figure_eight()], ids=["circle", "figure-eight"])
def test_without_normals_a_level_path_keeps_the_character_upright(path):
    q = aim(path)
    np.testing.assert_allclose(quat.rotate(q, UP), np.tile(UP, (len(path), 1)), atol=1e-9)
    np.testing.assert_allclose(quat.rotate(q, FWD), chords(path), atol=1e-12)


def test_figure_eight_inflections_do_not_flip_the_frame():
    p = figure_eight(400)
    for q in (aim(p), aim(p, normals=UP)):
        turn = np.arccos(np.clip(np.einsum("ij,ij->i", chords(p)[1:], chords(p)[:-1]), -1, 1))
        # Each frame turns by exactly the path's turn: no twist is ever added.
        np.testing.assert_allclose(step_angles(q), turn, atol=1e-7)
        assert step_angles(q).max() < 0.1


def test_without_normals_a_hump_pitches_the_character_without_rolling_it():
    x = np.linspace(-3.0, 3.0, 150)
    p = np.stack((np.zeros_like(x), np.exp(-x**2), x), axis=1)
    q = aim(p)
    side = quat.rotate(q, np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(side, np.tile([1.0, 0.0, 0.0], (150, 1)), atol=1e-9)
    up = quat.rotate(q, UP)
    assert np.all(up[:, 1] > 0.5)
    np.testing.assert_allclose(np.einsum("ij,ij->i", up, chords(p)), 0.0, atol=1e-12)


def test_without_normals_walking_back_down_a_slope_turns_round_not_over():
    along = unit(np.array([1.0, 0.5, 0.0]))
    s = np.r_[np.arange(20), 19 - np.arange(1, 20)] * 0.1
    p = s[:, None] * along
    q = aim(p)
    up = quat.rotate(q, UP)
    assert np.all(up[:, 1] > 0.8)
    np.testing.assert_allclose(up[20:], np.tile(up[0], (19, 1)), atol=1e-12)
    np.testing.assert_allclose(quat.rotate(q[20:], FWD), np.tile(-along, (19, 1)), atol=1e-12)


def test_sloped_ground_aims_along_the_slope_with_up_on_the_normal():
    n = unit(np.array([0.3, 1.0, -0.2]))
    across = unit(np.cross(n, [1.0, 0.0, 0.0]))
    along = np.cross(across, n)
    s = np.linspace(0.0, 4.0, 80)
    p = s[:, None] * along + np.sin(s)[:, None] * across
    q = aim(p, normals=n)
    np.testing.assert_allclose(quat.rotate(q, UP), np.tile(n, (80, 1)), atol=1e-12)
    np.testing.assert_allclose(quat.rotate(q, FWD), chords(p), atol=1e-12)


def test_per_frame_normals_over_a_bump_keep_up_on_each_normal():
    x = np.linspace(-2.0, 2.0, 60)
    p = np.stack((x, 0.3 * np.exp(-x**2), np.zeros_like(x)), axis=1)
    slope = -0.6 * x * np.exp(-x**2)
    normals = unit(np.stack((-slope, np.ones_like(x), np.zeros_like(x)), axis=1))
    q = aim(p, normals=normals)
    np.testing.assert_allclose(quat.rotate(q, UP), normals, atol=1e-12)
    forward = quat.rotate(q, FWD)
    np.testing.assert_allclose(np.einsum("ij,ij->i", forward, normals), 0.0, atol=1e-12)
    assert np.all(forward[:, 0] > 0.9)


def test_bouncing_and_vertical_moves_never_tip_the_character():
    t = np.arange(100.0)
    p = np.stack((0.05 * t, np.abs(np.sin(t / 5.0)), np.zeros_like(t)), axis=1)
    p[60:] = p[60]
    p[60:, 1] += np.linspace(0.0, 3.0, 40)  # straight up, no ground motion
    q = aim(p, normals=UP)
    np.testing.assert_allclose(quat.rotate(q, UP), np.tile(UP, (100, 1)), atol=1e-12)
    np.testing.assert_allclose(quat.rotate(q, FWD), np.tile([1.0, 0.0, 0.0], (100, 1)),
                               atol=1e-12)


def test_stop_and_go_holds_the_heading_during_stops():
    p = circle(90)
    p = np.concatenate((p[:31], np.repeat(p[30:31], 20, axis=0), p[31:]))
    q = aim(p, normals=UP)
    np.testing.assert_array_equal(q[31:51], np.tile(q[30], (20, 1)))
    np.testing.assert_allclose(quat.rotate(q[51], FWD), unit(p[51] - p[50]), atol=1e-12)


def test_min_speed_holds_instead_of_spinning_toward_noise():
    rng = np.random.default_rng(7)
    p = np.zeros((60, 3))
    p[:20, 0] = np.arange(20) * 0.1
    p[20:] = p[19]
    p[20:40] += rng.normal(scale=1e-3, size=(20, 3)) * [1, 0, 1]
    p[40:, 0] += np.arange(1, 21) * 0.1
    held = aim(p, normals=UP, min_speed=0.01)
    np.testing.assert_allclose(held[20:40], np.tile(held[19], (20, 1)), atol=1e-15)
    spinning = aim(p, normals=UP)
    assert step_angles(spinning[19:41]).max() > 1.0


def test_a_path_that_never_moves_keeps_the_rest_pose():
    q = aim(np.zeros((5, 3)), normals=UP)
    np.testing.assert_allclose(q, np.tile(quat.IDENTITY, (5, 1)), atol=1e-15)
    assert aim(np.zeros((1, 3))).shape == (1, 4)


def test_smoothing_damps_jitter():
    rng = np.random.default_rng(1)
    p = np.stack((np.arange(200) * 0.1, np.zeros(200), np.zeros(200)), axis=1)
    p[:, 2] += rng.normal(scale=0.01, size=200)
    heading = [quat.rotate(aim(p, normals=UP, smoothing=s), FWD) for s in (0.0, 3.0)]
    jitter = [np.std(np.arctan2(h[:, 2], h[:, 0])) for h in heading]
    assert jitter[1] < jitter[0] / 4.0


def test_smoothing_does_not_lag_a_sharp_turn_by_more_than_a_frame():
    p = np.zeros((80, 3))
    p[:41, 0] = np.arange(41) * 0.1
    p[41:, 0] = 4.0
    p[41:, 2] = np.arange(1, 40) * 0.1
    for s in (0.0, 1.0, 2.0, 4.0):
        h = quat.rotate(aim(p, normals=UP, smoothing=s), FWD)
        angle = np.arctan2(h[:, 2], h[:, 0])
        crossing = int(np.argmax(angle > np.pi / 4))
        assert abs(crossing - 41) <= 1, (s, crossing)


def test_rest_axes_of_a_z_up_character_are_respected():
    p = circle(50)[:, [0, 2, 1]]  # the same circle on a Z-up stage
    z = np.array([0.0, 0.0, 1.0])
    q = aim(p, normals=z, forward=(1, 0, 0), up=(0, 0, 1))
    np.testing.assert_allclose(quat.rotate(q, [1.0, 0.0, 0.0]), chords(p), atol=1e-12)
    np.testing.assert_allclose(quat.rotate(q, z), np.tile(z, (50, 1)), atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"positions": np.zeros((3, 2))}, "shape"),
        ({"positions": np.full((3, 3), np.nan)}, "not finite"),
        ({"positions": np.zeros((3, 3)), "normals": [0, 0, 0]}, "normals"),
        ({"positions": np.zeros((3, 3)), "normals": np.ones((2, 3))}, "normals"),
        ({"positions": np.zeros((3, 3)), "forward": (0, 1, 0)}, "perpendicular"),
        ({"positions": np.zeros((3, 3)), "forward": (0, 0, 0)}, "forward"),
        ({"positions": np.zeros((3, 3)), "min_speed": -1.0}, "min_speed"),
        ({"positions": np.zeros((3, 3)), "smoothing": np.nan}, "smoothing"),
    ],
)
def test_bad_input_is_a_clear_error(kwargs, message):
    with pytest.raises(PaloozaError, match=message):
        aim(**kwargs)
