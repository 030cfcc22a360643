"""Properties of the numeric APIs over random input (Hypothesis): rolling gives unit
quaternions and never NaN for finite input within palooza's limits, aiming and cycles
likewise, dent pulling moves only the region, limit points lie on the limit surface,
and invalid input raises PaloozaError, never another exception; on random closed and
open meshes the default pull returns finite positions or a one-line PaloozaError."""

import numpy as np
import pytest
from conftest import dented_torus, squeezed_limb
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.spatial import ConvexHull

from palooza import cycle, orient, rolling
from palooza.dent import Puller, pull
from palooza.errors import PaloozaError
from palooza.limits import MAX_COORDINATE
from palooza.polymesh import adjacency, rings, triangulate
from palooza.subdiv.mesh import Mesh

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])

coordinate = st.floats(-MAX_COORDINATE, MAX_COORDINATE, allow_nan=False)
length = st.floats(1e-6, 1e6)


@st.composite
def paths(draw, min_frames=1, max_frames=40, scales=(1e-3, 1.0, 1e3)):
    n = draw(st.integers(min_frames, max_frames))
    start = draw(hnp.arrays(float, 3, elements=st.floats(-1e6, 1e6)))
    # A step is still or moves at least 1e-6 units: smaller moves are round-off.
    step = st.one_of(st.just(0.0), st.floats(1e-3, 100), st.floats(-100, -1e-3))
    steps = draw(hnp.arrays(float, (n, 3), elements=step))
    return start + np.cumsum(steps, axis=0) * draw(st.sampled_from(scales))


@st.composite
def unit_vectors(draw):
    v = draw(hnp.arrays(float, 3, elements=st.floats(-1, 1)))
    if np.linalg.norm(v) < 1e-3:
        v = np.array([0.0, 1.0, 0.0])
    return v / np.linalg.norm(v)


def is_unit(q):
    return np.all(np.isfinite(q)) and np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)


@SETTINGS
@given(p=paths(), radius=length, normal=unit_vectors(), data=st.data())
def test_rolling_gives_unit_quaternions_for_any_finite_path(p, radius, normal, data):
    n = len(p)
    enabled = data.draw(hnp.arrays(bool, n))
    contact = data.draw(hnp.arrays(bool, n))
    q = rolling.roll(p, radius, normals=normal, enabled=enabled, contact=contact)
    assert q.shape == (n, 4) and is_unit(q)
    held = ~(enabled & contact)
    held[0] = False
    # A step that is off holds the orientation (to round-off: the chain renormalises).
    assert np.allclose(q[1:][held[1:]], q[:-1][held[1:]], rtol=0, atol=1e-12)


@SETTINGS
@given(p=paths(min_frames=2), radius=length, k=st.integers(0, 39))
def test_the_cached_roller_matches_roll_after_an_edit(p, radius, k):
    k = k % len(p)
    solver = rolling.Roller(p, radius)
    moved = p[k:] + 1.0
    solver.edit(k, moved)
    edited = np.concatenate([p[:k], moved])
    assert np.array_equal(solver.orientations(), rolling.roll(edited, radius))


@SETTINGS
@given(p=hnp.arrays(float, st.tuples(st.integers(0, 5), st.integers(0, 4)),
                    elements=st.floats(allow_nan=True, allow_infinity=True)),
       radius=st.one_of(st.floats(), hnp.arrays(float, st.integers(0, 6))),
       normals=st.one_of(st.none(), hnp.arrays(float, st.integers(0, 4))))
def test_rolling_rejects_bad_input_with_palooza_error_only(p, radius, normals):
    try:
        q = rolling.roll(p, radius, normals=normals)
    except PaloozaError:
        return
    assert is_unit(q)


@SETTINGS
@given(p=paths(), smoothing=st.floats(0, 50), forward=st.sampled_from(
    [(0, 0, 1), (1, 0, 0), (0, 0, -1)]), min_speed=st.one_of(st.none(), st.floats(0, 10)))
def test_aiming_gives_unit_quaternions_for_any_finite_path(p, smoothing, forward, min_speed):
    q = orient.aim(p, normals=(0, 1, 0), forward=forward, smoothing=smoothing,
                   min_speed=min_speed)
    assert q.shape == (len(p), 4) and is_unit(q)


@SETTINGS
@given(p=paths(), stride=length, cycle_length=st.floats(1, 100), start=st.floats(-1e3, 1e3))
def test_cycle_frames_stay_in_the_cycle(p, stride, cycle_length, start):
    c = cycle.cycle_frames(p, stride, cycle_length, normals=(0, 1, 0), start=start)
    assert np.all(np.isfinite(c)) and np.all((c >= 0) & (c <= cycle_length))


@SETTINGS
@given(p=paths(min_frames=2, max_frames=12, scales=(1e-3, 1.0)), stride=st.floats(1, 10),
       cycle_length=st.floats(4, 24), ease=st.floats(0, 5))
def test_retimed_source_frames_run_forward_within_the_blocking(p, stride, cycle_length, ease):
    try:
        source = cycle.retime(p, stride, cycle_length, ease=ease)
    except PaloozaError as exc:
        assert "memory budget" in str(exc)
        return
    assert np.all(np.isfinite(source))
    assert source[0] == 0 and np.all(np.diff(source) >= -1e-9)
    assert source[-1] <= len(p) - 1 + 1e-9


def _grid(n):
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    V = np.c_[i.ravel(), j.ravel(), np.zeros(i.size)].astype(float) / n
    k = (np.arange(n)[:, None] * (n + 1) + np.arange(n)).ravel()
    return V, np.c_[k, k + n + 1, k + n + 2, k + 1]


GRID_V, GRID_F = _grid(8)


@settings(max_examples=25, deadline=None)
@given(dents=hnp.arrays(float, len(GRID_V), elements=st.floats(-0.2, 0.2)),
       region=hnp.arrays(bool, len(GRID_V)))
def test_dent_pulling_moves_the_region_only(dents, region):
    V = GRID_V.copy()
    V[:, 2] = dents
    try:
        out = pull(V, GRID_F, region)
    except PaloozaError:
        return  # an empty region, or one that covers everything
    assert np.all(np.isfinite(out))
    assert np.array_equal(out[~region], V[~region])


def test_a_hole_leaving_nothing_fixed_to_validate_from_falls_back_to_the_safe_fill():
    """Found by the property above: on a small open grid with all but a corner painted,
    the validation's left-out holes reach every vertex, and their fills were singular
    (SuperLU's RuntimeError); now such a hole scores nothing and the biharmonic fill
    is used."""
    V = GRID_V.copy()
    V[:, 2] = -0.0390625
    for i, z in {0: 0.0, 1: 0.0, 6: 0.09375, 9: 0.0, 15: 0.0, 17: 0.01953125, 18: 0.0, 19: 0.0,
                 25: 0.0, 27: 0.0, 29: 2.22044605e-16, 30: 0.09765625, 32: 0.0, 43: 0.125,
                 46: 0.0, 48: 0.0, 49: 0.125, 54: 0.100576053, 55: 0.0, 61: 0.0}.items():
        V[i, 2] = z
    region = np.arange(len(V)) > 0
    out = pull(V, GRID_F, region)
    np.testing.assert_array_equal(out, pull(V, GRID_F, region, method="biharmonic"))


def _random_mesh(rng):
    """A small manifold mesh of one of four kinds: closed (random points on a sphere,
    their hull; a torus), open (an elliptic cylinder with two borders), or a sphere
    beside a grid of quads (two pieces)."""
    kind = rng.integers(4)
    n, m, seed = int(rng.integers(3, 25)), int(rng.integers(3, 15)), int(rng.integers(1000))
    if kind == 1:
        truth, _, F, _ = dented_torus(n, m, seed=seed)
        return truth, F
    if kind == 2:
        rest, _, F, _ = squeezed_limb(n, m, seed=seed)
        return rest, F
    P = rng.normal(size=(int(rng.integers(6, 300)), 3))
    P /= np.linalg.norm(P, axis=1)[:, None]
    V, F = P, ConvexHull(P).simplices
    if kind == 3:
        G, Q = _grid(int(rng.integers(2, 9)))
        V, F = np.r_[V, G + [3.0, 0.0, 0.0]], [*map(list, F), *map(list, Q + len(V))]
    return V, F


def _random_dent(rng):
    """A random mesh (:func:`_random_mesh`), a region of one to three balls of rings
    (hard or soft weights) and its mask, and the region's random displacement."""
    V, F = _random_mesh(rng)
    A = adjacency(triangulate(F, V), len(V))
    region = np.zeros(len(V), dtype=bool)
    for _ in range(int(rng.integers(1, 4))):
        centre = np.zeros(len(V), dtype=bool)
        centre[rng.integers(len(V))] = True
        region |= centre | np.any(rings(A, centre, int(rng.integers(1, 6))), axis=0)
    weights = rng.random(len(V)) * region if rng.random() < 0.3 else region
    dent = region[:, None] * rng.normal(size=V.shape) * rng.choice([0.0, 0.02, 0.2])
    return V, F, weights, region, dent


def _pulls_or_fails_cleanly(V, F, weights, region, **options):
    """pull and a Puller's first frame agree, are finite and move the region only, or
    both raise a one-line PaloozaError."""
    try:
        out = pull(V, F, weights, **options)
    except PaloozaError as error:
        assert "\n" not in str(error)
        with pytest.raises(PaloozaError):
            Puller(V, F, weights, **options)(V)
        return
    assert np.all(np.isfinite(out))
    assert np.array_equal(out[~region], V[~region])
    np.testing.assert_array_equal(Puller(V, F, weights, **options)(V), out)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_dent_pulling_on_random_meshes_gives_a_result_or_a_palooza_error(seed):
    """Random manifold meshes, regions and dents: a result or a one-line PaloozaError."""
    V, F, weights, region, dent = _random_dent(np.random.default_rng(seed))
    _pulls_or_fails_cleanly(V + dent, F, weights, region)


@pytest.mark.filterwarnings("error::RuntimeWarning")
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
@example(seed=0)  # a piece of the mesh with no rings beyond the near ones: a NaN fit
@example(seed=38)  # a ring of one vertex to fit on: the fit's scale was 0, a LinAlgError
def test_the_rest_mode_on_random_meshes_gives_a_result_or_a_palooza_error(seed):
    """The same with a rest pose: the undented mesh, posed by a random affine map and a
    smooth wave before the dent, and no NaN on the way (no RuntimeWarning)."""
    rng = np.random.default_rng(seed)
    rest, F, weights, region, dent = _random_dent(rng)
    posed = rest @ (np.eye(3) + 0.2 * rng.normal(size=(3, 3))).T
    posed += 0.05 * np.sin(3.0 * rest[:, [1, 2, 0]])
    _pulls_or_fails_cleanly(posed + dent, F, weights, region, rest=rest)


SURFACE = Mesh(GRID_V + np.c_[np.zeros((len(GRID_V), 2)),
                              0.1 * np.sin(6 * GRID_V[:, 0]) * np.cos(5 * GRID_V[:, 1])],
               np.full(len(GRID_F), 4), GRID_F.ravel())


@settings(max_examples=30, deadline=None)
@given(face=hnp.arrays(np.int64, 16, elements=st.integers(0, len(GRID_F) - 1)),
       u=hnp.arrays(float, 16, elements=st.floats(0, 1)),
       v=hnp.arrays(float, 16, elements=st.floats(0, 1)))
def test_limit_points_lie_on_the_limit_surface(face, u, v):
    P = SURFACE.evaluate(face, u, v)[0]
    hit = SURFACE.closest_point(P)
    assert np.all(hit.distance < 1e-7), hit.distance.max()


@SETTINGS
@given(p=hnp.arrays(float, st.tuples(st.integers(0, 5), st.integers(0, 4)),
                    elements=st.floats(allow_nan=True, allow_infinity=True)),
       x=st.floats(allow_nan=True, allow_infinity=True),
       tool=st.sampled_from(["aim", "cycle_frames", "retime"]))
# A subnormal stride: 8 / stride overflowed to inf and the frames came back NaN.
@example(p=np.zeros((1, 3)), x=2.225073858507203e-309, tool="cycle_frames")
def test_path_tools_reject_bad_input_with_palooza_error_only(p, x, tool):
    call = {"aim": lambda: orient.aim(p, smoothing=abs(x)),
            "cycle_frames": lambda: cycle.cycle_frames(p, x, 8.0, start=x),
            "retime": lambda: cycle.retime(p, x, 8.0, ease=abs(x))}[tool]
    try:
        out = call()
    except PaloozaError:
        return
    assert np.all(np.isfinite(out))
