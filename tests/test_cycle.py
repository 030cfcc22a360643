"""Walk cycles linked to speed, blocking retimed to a cycle, and the foot-slide bound."""

import numpy as np
import pytest
from scipy.integrate import quad

from palooza import PaloozaError
from palooza.cycle import cycle_frames, retime
from palooza.geometry import quaternion as quat
from palooza.geometry.path import keyed_curve
from palooza.orient import aim
from palooza.walkcycle import feet, stance_slide

UP = np.array([0.0, 1.0, 0.0])
STRIDE, LENGTH = 1.2, 24.0


def arc(n=400, radius=10.0, speed0=0.01, accel=4e-4):
    """An accelerating walk along a circular arc (radius in strides), on level ground."""
    t = np.arange(n, dtype=float)
    theta = (speed0 * t + 0.5 * accel * t**2) * STRIDE / radius
    return np.stack((radius * np.sin(theta), np.zeros(n), radius * (1 - np.cos(theta))), axis=1)


def test_cycle_frame_is_proportional_to_distance_travelled():
    rng = np.random.default_rng(0)
    steps = rng.uniform(0.0, 0.2, size=(50, 3)) * [1, 0, 1]
    p = np.cumsum(steps, axis=0)
    phase = cycle_frames(p, STRIDE, LENGTH, normals=UP, wrap=False)
    distance = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))))
    np.testing.assert_allclose(phase, distance * LENGTH / STRIDE, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(cycle_frames(p, STRIDE, LENGTH), np.mod(phase, LENGTH))


def test_one_stride_of_travel_plays_exactly_one_cycle():
    p = np.stack((np.linspace(0.0, 3 * STRIDE, 61), np.zeros(61), np.zeros(61)), axis=1)
    phase = cycle_frames(p, STRIDE, LENGTH, wrap=False, start=5.0)
    assert phase[0] == 5.0
    assert phase[-1] == pytest.approx(5.0 + 3 * LENGTH, rel=1e-12)


def test_cycle_stops_with_the_character_and_only_ground_motion_counts():
    p = np.zeros((40, 3))
    p[:10, 0] = np.arange(10) * 0.1
    p[10:] = p[9]
    p[20:30, 1] = np.abs(np.sin(np.arange(10)))  # hops in place
    phase = cycle_frames(p, STRIDE, LENGTH, normals=UP, wrap=False)
    np.testing.assert_array_equal(phase[9:], np.full(31, phase[9]))
    bobbing = cycle_frames(p, STRIDE, LENGTH, wrap=False)
    assert bobbing[-1] > phase[-1]


def test_cycle_runs_backwards_when_walking_backwards():
    p = np.stack((np.zeros(30), np.zeros(30), np.r_[np.arange(15), 14 - np.arange(15)] * 0.1),
                 axis=1)
    phase = cycle_frames(p, STRIDE, LENGTH, normals=UP, facing=(0, 0, 1), wrap=False)
    assert phase[14] == pytest.approx(1.4 * LENGTH / STRIDE)
    assert phase[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(phase[15:]) < 0)


@pytest.mark.parametrize("radius", [10.0, 20.0])
def test_feet_do_not_slide_on_a_curved_accelerating_path(radius):
    p = arc(radius=radius * STRIDE)
    q = aim(p, normals=UP)
    phase = cycle_frames(p, STRIDE, LENGTH, normals=UP, wrap=False)
    local, step = feet(phase, STRIDE, LENGTH)
    world = p[:, None, :] + quat.rotate(q[:, None, :], local)
    assert len(np.unique(step[step >= 0])) >= 6  # several planted steps
    assert stance_slide(world, step) < 0.01 * STRIDE


def test_feet_are_exactly_planted_on_a_straight_accelerating_path():
    t = np.arange(200.0)
    p = np.stack((0.02 * t + 2e-4 * t**2, np.zeros(200), np.zeros(200)), axis=1)
    q = aim(p, normals=UP)
    local, step = feet(cycle_frames(p, STRIDE, LENGTH, normals=UP, wrap=False), STRIDE, LENGTH)
    world = p[:, None, :] + quat.rotate(q[:, None, :], local)
    assert stance_slide(world, step) < 1e-12


def test_an_unlinked_cycle_slides_so_the_measure_can_fail():
    p = arc()
    q = aim(p, normals=UP)
    phase = np.arange(len(p)) * 1.0  # the cycle's own speed, not the character's
    local, step = feet(phase, STRIDE, LENGTH)
    world = p[:, None, :] + quat.rotate(q[:, None, :], local)
    assert stance_slide(world, step) > 0.1 * STRIDE


def test_walk_cycle_alternates_feet_with_double_support():
    local, step = feet(np.arange(48.0), STRIDE, LENGTH, duty=0.6)
    stance = step >= 0
    assert stance.sum(axis=0).tolist() == [30, 30]  # 0.6 of 24 frames, twice, rounded up
    assert np.all(stance.any(axis=1))
    np.testing.assert_allclose(local[stance][:, 1], 0.0)
    assert np.all(local[~stance][:, 1] >= 0.0)
    assert sorted(set(step[:, 0]) - {-1}) == [0, 1] and sorted(set(step[:, 1]) - {-1}) == [0, 1, 2]
    lateral = local[:, :, 0]
    assert np.all(lateral[:, 0] > 0) and np.all(lateral[:, 1] < 0)


def test_stances_are_told_apart_even_when_a_swing_falls_between_two_frames():
    phase = np.array([0.0, 10.0, 25.0])  # 25 = one cycle and 1 frame: a new stance
    _, step = feet(phase, STRIDE, LENGTH)
    assert step[:, 0].tolist() == [0, 0, 1]
    world = np.zeros((3, 2, 3))
    world[2, 0] = [STRIDE, 0.0, 0.0]
    assert stance_slide(world, step) == 0.0


def arc_lengths(p, times):
    """Independent check: adaptive quadrature of the keyed path's speed between times."""
    velocity = keyed_curve(p).derivative()

    def speed(t):
        return float(np.linalg.norm(velocity(t)))

    return np.array([quad(speed, a, b, epsabs=1e-13, epsrel=1e-12, limit=200,
                          points=np.arange(np.floor(a) + 1, np.ceil(b)) if b - a > 0 else None)[0]
                     for a, b in zip(times[:-1], times[1:], strict=True)])


def blocking(n=50):
    t = np.arange(n, dtype=float)
    theta = 4.0 * (t / n) ** 2  # keyed with a slow start and a fast end
    return np.stack((3 * np.cos(theta), 0.1 * np.sin(3 * theta), 2 * np.sin(theta)), axis=1)


def test_retime_moves_at_constant_speed_within_1e6():
    p = blocking()
    src = retime(p, STRIDE, LENGTH)
    steps = arc_lengths(p, src)
    speed = STRIDE / LENGTH
    np.testing.assert_allclose(steps[:-1], speed, rtol=1e-6)
    assert 0.0 < steps[-1] <= speed * (1 + 1e-9)
    assert src[0] == 0.0 and src[-1] == pytest.approx(len(p) - 1)


def test_retime_output_length_follows_the_path_length():
    p = blocking()
    length = arc_lengths(p, np.array([0.0, len(p) - 1.0]))[0]
    for stride in (0.6, 1.2, 2.4):
        src = retime(p, stride, LENGTH)
        assert len(src) == int(np.ceil(length / (stride / LENGTH))) + 1


def test_retime_eases_in_and_out_from_rest():
    p = blocking()
    src = retime(p, STRIDE, LENGTH, ease=8)
    steps = arc_lengths(p, src) / (STRIDE / LENGTH)
    assert steps[0] < 0.05 and steps[-1] < 0.05
    assert np.all(np.diff(steps[:8]) > 0) and np.all(np.diff(steps[-8:]) < 0)
    cruise = steps[9:-9]
    np.testing.assert_allclose(cruise, 1.0, rtol=1e-6)
    assert src[-1] == pytest.approx(len(p) - 1)


def test_retime_keeps_holds_and_eases_into_and_out_of_them():
    p = blocking()
    p = np.concatenate((p[:21], np.repeat(p[20:21], 10, axis=0), p[21:]))
    src = retime(p, STRIDE, LENGTH, ease=5)
    held = np.flatnonzero((src >= 20) & (src <= 30))
    np.testing.assert_allclose(src[held], 20 + np.arange(len(held)))
    assert len(held) == 11
    steps = arc_lengths(p, src) / (STRIDE / LENGTH)
    assert steps[held[0] - 1] < 0.05 and steps[held[-1]] < 0.05


def test_retime_of_a_still_path_keeps_its_duration():
    src = retime(np.zeros((12, 3)), STRIDE, LENGTH)
    np.testing.assert_allclose(src, np.arange(12.0))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: cycle_frames(np.zeros((3, 3)), 0.0, 24), "stride"),
        (lambda: cycle_frames(np.zeros((3, 3)), 1.0, -2), "cycle_length"),
        (lambda: cycle_frames(np.zeros((3, 3)), 1.0, 24, facing=(0, 0, 0)), "facing"),
        (lambda: retime(np.zeros((3, 2)), 1.0, 24), "shape"),
        (lambda: retime(np.zeros((3, 3)), np.nan, 24), "stride"),
        (lambda: retime(np.zeros((3, 3)), 1.0, 24, ease=-1), "ease"),
        (lambda: feet(np.zeros(3), 1.0, 24, duty=1.5), "duty"),
    ],
)
def test_bad_input_is_a_clear_error(call, message):
    with pytest.raises(PaloozaError, match=message):
        call()
