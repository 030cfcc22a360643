"""What ``palooza.polymesh`` promises: one error message per defect, the fan triangulations
subdiv, dent and the viewer rely on, and the adjacency dent grows its rings with."""

import numpy as np
import pytest

from palooza.errors import PaloozaError
from palooza.polymesh import (
    adjacency,
    best_fan_corners,
    border_vertices,
    check_manifold,
    corners,
    edge_table,
    face_arrays,
    fan_faces,
    fan_triangles,
    half_edges,
    orient,
    rings,
    triangulate,
    twins,
    validate,
    validate_triangles,
)
from palooza.subdiv.mesh import Mesh


def square_grid(n=3):
    """Points and (counts, indices) of an n x n grid of unit quads, counter-clockwise."""
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    points = np.stack((x.ravel(), y.ravel(), np.zeros(x.size)), axis=1)
    a = (np.arange(n)[:, None] * (n + 1) + np.arange(n)).ravel()
    quads = np.stack((a, a + 1, a + n + 2, a + n + 1), axis=1)
    return points, np.full(len(quads), 4), quads.ravel()


def test_faces_in_every_accepted_form_give_the_same_counts_and_indices():
    quads = np.array([[0, 1, 2, 3], [1, 4, 5, 2]])
    for faces in (quads, quads.tolist(), [np.array(f) for f in quads]):
        counts, indices = face_arrays(faces)
        assert counts.tolist() == [4, 4] and indices.tolist() == quads.ravel().tolist()
        assert counts.dtype == indices.dtype == np.int64
    counts, indices = face_arrays([[0, 1, 2], [0, 2, 3, 4, 5]])
    assert counts.tolist() == [3, 5] and indices.tolist() == [0, 1, 2, 0, 2, 3, 4, 5]


GOOD = dict(points=np.eye(4, 3), counts=[3, 3], indices=[0, 1, 2, 0, 2, 3])
NAN = np.eye(4, 3)
NAN[[1, 3], 2] = np.inf


@pytest.mark.parametrize("change, message", [
    (dict(points=np.zeros((4, 2))), r"points must be an \(n, 3\) array \(got shape \(4, 2\)\)"),
    (dict(points=NAN), r"2 points have NaN or infinite coordinates \(first: 1, 3\)"),
    (dict(counts=[], indices=[]), "the mesh has no faces"),
    (dict(counts=[3, 2, 1], indices=[0, 1, 2, 0, 2, 3]),
     r"face 1 has 2 corners \(at least 3 needed\)"),
    (dict(counts=[3, 4]), "faceVertexCounts sum to 7 but there are 6 faceVertexIndices"),
    (dict(indices=[0, 1, 2, 0, 2, 7]), "face 1 uses vertex 7, out of range for 4 points"),
    (dict(indices=[0, 1, 2, 0, 2, 0]), "face 1 uses vertex 0 more than once"),
], ids=["shape", "finite", "no faces", "two corners", "counts", "range", "repeated vertex"])
def test_each_defect_has_one_message_naming_where_it_is(change, message):
    kw = dict(GOOD, **change)
    with pytest.raises(PaloozaError, match=message):
        validate(kw["points"], kw["counts"], kw["indices"])


def test_subdiv_and_dent_report_a_defect_in_the_same_words():
    points, counts, indices = square_grid(2)
    indices = indices.copy()
    indices[5] = indices[4]
    triangles = triangulate(np.split(indices, 4), points)
    for check in (lambda: Mesh(points, counts, indices),
                  lambda: validate_triangles(points, np.r_[triangles, [[0, 0, 1]]])):
        with pytest.raises(PaloozaError, match=r"uses vertex \d+ more than once"):
            check()


def test_validate_returns_float64_points_and_int64_faces():
    points, counts, indices = validate(np.eye(3, dtype=np.float32), [3], np.array([0, 1, 2],
                                                                                 np.int32))
    assert points.dtype == np.float64 and counts.dtype == indices.dtype == np.int64


def test_an_edge_of_three_faces_is_named():
    points = np.eye(5, 3)
    with pytest.raises(PaloozaError, match=r"1 edges are shared by more than two faces "
                                           r"\(edges 0-1\)"):
        check_manifold(np.full(3, 3), np.array([0, 1, 2, 1, 0, 3, 0, 1, 4]), len(points))


def test_faces_running_an_edge_the_same_way_are_named_by_subdiv_only():
    points, counts, indices = square_grid(1)
    points = np.concatenate((points, [[2.0, 0.0, 0.0], [2.0, 1.0, 0.0]]))
    counts, indices = np.array([4, 4]), np.r_[indices, [1, 3, 5, 4]]
    check_manifold(counts, indices, len(points))
    with pytest.raises(PaloozaError, match="inconsistent face orientation: faces 0 and 1 "
                                           "run edge 1-3 the same way"):
        Mesh(points, counts, indices)


@pytest.mark.parametrize("closed", [False, True], ids=["open fans", "closed fans"])
def test_a_vertex_joining_two_fans_is_named(closed):
    # Two tetrahedra (closed) or two of their faces' fans (open) meeting at vertex 0.
    tet = np.array([[0, 2, 1], [0, 3, 2], [0, 1, 3], [1, 2, 3]])
    faces = np.concatenate((tet[:3 + closed], tet[:3 + closed] + np.where(tet[:3 + closed],
                                                                            3, 0)))
    points = np.random.default_rng(0).normal(size=(7, 3))
    with pytest.raises(PaloozaError, match=r"1 vertices join separate fans of faces "
                                           r"\(vertices 0\)"):
        check_manifold(np.full(len(faces), 3), faces.ravel(), len(points))
    if closed:
        with pytest.raises(PaloozaError, match="separate fans"):
            Mesh(points, np.full(len(faces), 3), faces.ravel())


def test_zero_area_triangles_are_named():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]])
    with pytest.raises(PaloozaError, match=r"1 degenerate faces \(zero area\), triangles 1"):
        validate_triangles(points, np.array([[0, 1, 3], [0, 1, 2]]))


def test_plain_fan_goes_face_by_face_from_corner_zero():
    tris = fan_triangles([3, 5, 4], [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11])
    assert tris.tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [3, 6, 7],
                             [8, 9, 10], [8, 10, 11]]
    assert fan_faces([3, 5, 4]).tolist() == [0, 1, 1, 1, 2, 2]


def test_fan_from_a_given_corner_keeps_the_winding():
    assert fan_triangles([4], [10, 11, 12, 13], start=[1]).tolist() == [[11, 12, 13],
                                                                         [11, 13, 10]]


def test_best_fan_avoids_a_straight_corner():
    # A quad whose corner 1 lies on the segment 0-2: fanning from 0 gives a zero-area
    # triangle, fanning from the straight corner 1 gives two proper ones.
    points = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]])
    assert best_fan_corners(points, [4], [0, 1, 2, 3]).tolist() == [1]
    assert triangulate([[0, 1, 2, 3]], points).tolist() == [[1, 2, 3], [1, 3, 0]]
    assert triangulate([[0, 1, 2, 3]]).tolist() == [[0, 1, 2], [0, 2, 3]]
    assert best_fan_corners(np.full((4, 3), np.nan), [4], [0, 1, 2, 3]).tolist() == [0]


def test_triangulate_orders_by_size_then_fan_position_then_face():
    faces = [[0, 1, 2, 3], [4, 5, 6], [7, 8, 9, 10], [11, 12, 13, 14, 15]]
    assert triangulate(faces).tolist() == [
        [4, 5, 6],
        [0, 1, 2], [7, 8, 9], [0, 2, 3], [7, 9, 10],
        [11, 12, 13], [11, 13, 14], [11, 14, 15],
    ]


def test_faces_of_fewer_than_three_corners_cannot_be_triangulated():
    with pytest.raises(PaloozaError, match=r"face 1 has 2 corners \(at least 3 needed\)"):
        triangulate([[0, 1, 2], [2, 3]])
    with pytest.raises(PaloozaError, match="the mesh has no faces"):
        triangulate(np.zeros((0, 3), dtype=int))


def test_half_edges_twins_and_edges_of_polygons():
    points, counts, indices = square_grid(1)
    counts, indices = np.array([4, 3]), np.r_[indices, [1, 4, 2]]
    half = half_edges(counts, indices)
    assert half.tolist() == [[0, 1], [1, 3], [3, 2], [2, 0], [1, 4], [4, 2], [2, 1]]
    face, nxt, prv = corners(counts)
    assert face.tolist() == [0, 0, 0, 0, 1, 1, 1]
    assert nxt.tolist() == [1, 2, 3, 0, 5, 6, 4] and prv.tolist() == [3, 0, 1, 2, 6, 4, 5]
    edges, edge, count = edge_table(half, 5)
    assert edges.tolist() == [[0, 1], [0, 2], [1, 2], [1, 3], [1, 4], [2, 3], [2, 4]]
    assert count.tolist() == [1, 1, 1, 1, 1, 1, 1]
    # the grid's two quads share edge 1-4 (corner 1 of face 0, corner 3 of face 1)
    points, counts, indices = square_grid(2)
    edges, edge, count = edge_table(half_edges(counts, indices), len(points))
    twin = twins(edge, count)
    assert (twin[twin >= 0] >= 0).all() and np.array_equal(twin[twin[twin >= 0]],
                                                           np.flatnonzero(twin >= 0))
    assert twin[1] == 4 + 3 and count.sum() == len(indices)


def test_border_vertices_adjacency_and_rings_of_a_grid():
    points, counts, indices = square_grid(3)
    quads = indices.reshape(-1, 4)
    border = border_vertices(quads, len(points))
    assert np.flatnonzero(~border).tolist() == [5, 6, 9, 10]
    A = adjacency(quads, len(points))
    assert A[0].indices.tolist() == [1, 4] and (A != A.T).nnz == 0
    seed = np.zeros(len(points), dtype=bool)
    seed[0] = True
    one, two = rings(A, seed, 2)
    assert np.flatnonzero(one).tolist() == [1, 4]
    assert np.flatnonzero(two).tolist() == [2, 5, 8]
    tris = triangulate(quads, points)
    np.testing.assert_array_equal(border_vertices(tris, len(points)), border)


def test_the_topology_of_a_face_array_is_shared_and_follows_its_contents():
    points, counts, indices = square_grid(3)
    quads = indices.reshape(-1, 4)
    A = adjacency(quads, len(points))
    assert adjacency(quads, len(points)) is A
    with pytest.raises(ValueError, match="read-only"):
        A.data[0] = 2.0
    border = border_vertices(quads, len(points))
    border[:] = False  # a copy: the next caller's mask is whole
    assert border_vertices(quads, len(points)).sum() == 12
    a, b, c, d = quads[-1]
    quads[-1] = [a, c, b, d]  # changed in place: its diagonals become edges
    again = adjacency(quads, len(points))
    assert (again != A).nnz > 0
    expected = adjacency([list(face) for face in quads], len(points))
    assert (again != expected).nnz == 0


def opposite_everywhere(triangles, n):
    """Whether every interior edge's two triangles run it opposite ways."""
    half = half_edges(np.full(len(triangles), 3), triangles.ravel())
    _, edge, count = edge_table(half, n)
    twin = twins(edge, count)
    inner = twin >= 0
    return bool(np.all(half[inner, 0] == half[twin[inner], 1]))


@pytest.mark.parametrize("closed", [False, True])
def test_orient_reverses_the_fewest_triangles_for_one_winding_per_piece(closed):
    points, counts, indices = square_grid(6)
    tris = triangulate(indices.reshape(-1, 4))
    if closed:  # a second piece, a closed octahedron, wound the other way round
        octahedron = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                               [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]) + len(points)
        tris = np.concatenate((tris, octahedron[:, ::-1]))
    n = int(tris.max()) + 1
    assert opposite_everywhere(tris, n)
    scrambled = tris.copy()
    flip = np.random.default_rng(2).random(len(tris)) < 0.3
    scrambled[flip] = scrambled[flip][:, ::-1]
    assert not opposite_everywhere(scrambled, n)
    fixed = orient(scrambled, n)
    assert opposite_everywhere(fixed, n)
    # The winding most triangles of each piece had, the input's here, comes back.
    np.testing.assert_array_equal(fixed, tris)


def test_orient_leaves_a_moebius_strip_as_it_is():
    k = 8  # quads around a loop, joined with a half twist
    top, bottom = np.arange(k), np.arange(k) + k
    nxt_top = np.r_[top[1:], bottom[0]]
    nxt_bottom = np.r_[bottom[1:], top[0]]
    quads = np.stack((top, nxt_top, nxt_bottom, bottom), axis=1)
    tris = triangulate(quads)
    assert not opposite_everywhere(tris, 2 * k)  # no winding of it is
    np.testing.assert_array_equal(orient(tris, 2 * k), tris)
