"""The hamster-ball rig: the character follows the ball; guides stay on the inner shell."""

import numpy as np
import pytest

from palooza import PaloozaError
from palooza.geometry import quaternion as quat
from palooza.geometry import sphere
from palooza.rig import follow, guide, inner_radius
from palooza.rolling import roll


def ball_path(n=60):
    t = np.linspace(0.0, 3.0, n)
    return np.stack((2 * np.sin(t), np.full(n, 0.6), 3 * t), axis=1)


def test_character_translates_with_the_ball_and_keeps_its_offset():
    centres = ball_path()
    root = follow(centres, offset=(0.0, -0.2, 0.0))
    np.testing.assert_allclose(root - centres, np.tile([0.0, -0.2, 0.0], (60, 1)))


def test_angles_and_direction_round_trip():
    az = np.linspace(-3.0, 3.0, 13)
    el = np.linspace(-1.5, 1.5, 13)
    d = sphere.direction(az, el)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    back_az, back_el = sphere.angles(d)
    np.testing.assert_allclose(back_az, az, atol=1e-12)
    np.testing.assert_allclose(back_el, el, atol=1e-12)


def test_guide_stays_on_the_inner_surface_in_both_modes():
    centres = ball_path()
    q = roll(centres, 0.6)
    rolls = np.arange(60) % 20 < 10
    g = guide(sphere.direction(0.3, -0.8), centres, q, inner_radius(0.6, 0.05), rolls)
    np.testing.assert_allclose(np.linalg.norm(g.positions - centres, axis=1), 0.55, rtol=1e-12)


def test_rolling_guide_is_fixed_in_ball_space():
    centres = ball_path()
    q = roll(centres, 0.6)
    g = guide(sphere.direction(0.0, -1.2), centres, q, 0.55, np.ones(60, dtype=bool))
    in_ball = quat.rotate(quat.conjugate(q), g.directions)
    np.testing.assert_allclose(in_ball, np.tile(in_ball[0], (60, 1)), atol=1e-12)
    assert np.ptp(g.azimuth) < 1e-9 and np.ptp(g.elevation) < 1e-9


def test_sliding_guide_is_fixed_in_character_space():
    centres = ball_path()
    q = roll(centres, 0.6)
    heading = quat.from_axis_angle(np.tile([0.0, 1.0, 0.0], (60, 1)), np.linspace(0, 1, 60))
    start = sphere.direction(0.5, -1.0)
    g = guide(start, centres, q, 0.55, np.zeros(60, dtype=bool), character=heading)
    np.testing.assert_allclose(quat.rotate(quat.conjugate(heading), g.directions),
                               np.tile(start, (60, 1)), atol=1e-12)


def test_mode_switches_convert_parameters_without_a_jump():
    centres = ball_path()
    q = roll(centres, 0.6)
    rolls = np.zeros(60, dtype=bool)
    rolls[15:35] = True
    g = guide(sphere.direction(0.2, -1.0), centres, q, 0.55, rolls)
    relative = g.directions
    jumps = np.linalg.norm(np.diff(relative, axis=0), axis=1)
    ball_step = quat.angle(quat.multiply(q[1:], quat.conjugate(q[:-1])))
    # Each step moves the guide at most by the ball's own rotation of that step.
    assert np.all(jumps <= ball_step * 1.0000001 + 1e-12)
    # Sliding (character at rest) the world direction holds exactly, across the switch.
    np.testing.assert_allclose(relative[35:], np.tile(relative[34], (25, 1)), atol=1e-12)
    # The parameters are re-expressed in the new space at each switch.
    assert abs(g.azimuth[15] - g.azimuth[14]) + abs(g.elevation[15] - g.elevation[14]) > 1e-3


def test_sliding_guide_follows_the_animators_target_projected_on_the_shell():
    centres = ball_path()
    q = roll(centres, 0.6)
    targets = centres + sphere.direction(np.linspace(0, 2, 60), -0.6) * 3.0
    start = sphere.project(targets[0], centres[0], 0.55) - centres[0]
    g = guide(start, centres, q, 0.55, np.zeros(60, dtype=bool), targets=targets)
    np.testing.assert_allclose(g.positions, sphere.project(targets, centres, 0.55), atol=1e-9)


def test_bad_rig_input_is_a_clear_error():
    with pytest.raises(PaloozaError, match="no room"):
        inner_radius(0.5, 0.5)
    with pytest.raises(PaloozaError, match="disagree"):
        guide([0, -1, 0], ball_path(), np.tile(quat.IDENTITY, (3, 1)), 0.5, np.ones(60, bool))
    with pytest.raises(PaloozaError, match="centre"):
        sphere.project(np.zeros(3), np.zeros(3), 1.0)
