"""Dent pulling on inputs the generated benchmark family found hard: several dents in one
region of a closed surface, a band beside a patch, and the biharmonic yardstick."""

import numpy as np
import pytest
from conftest import dented_sphere_patch, squeezed_limb
from dent_cases import belly, elbow, grid_faces
from dent_family import biharmonic_reference, held_out_surfaces, make_case, surfaces
from scipy.spatial import ConvexHull

from palooza import PaloozaError
from palooza.dent import pull
from palooza.dent.fairing import (
    BASES,
    FLAT,
    MARGIN,
    MARGINS,
    OFF_FIT,
    border_fill,
    dented_border,
    flat_surroundings,
    ranked_winners,
    region_parts,
    validated_fill,
    validation_scores,
)
from palooza.dent.loft import LoftBase, annulus_sides
from palooza.dent.operators import mass_matrix
from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.dent.pull import DentPatch
from palooza.dent.quadric import QuadricBase
from palooza.dent.rest import RestFill
from palooza.polymesh import adjacency, border_vertices, rings, triangulate

AXES = np.array([1.0, 0.75, 1.25])


def closed_ellipsoid(n=1500):
    """A closed ellipsoid meshed as the hull of evenly spread points (Fibonacci spiral)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    a = np.pi * (1.0 + 5 ** 0.5) * k
    S = np.c_[np.sqrt(1 - z * z) * np.cos(a), np.sqrt(1 - z * z) * np.sin(a), z]
    F = ConvexHull(S).simplices
    V = S * AXES
    normals = V / AXES ** 2
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    out = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    flip = np.sum(out * V[F].mean(axis=1), axis=1) < 0
    F[flip] = F[flip][:, ::-1]
    return V, F, normals


def two_dents(V, normals, centres, width=0.3, depth=0.06):
    """V with a pit pressed in at each of the centre directions; the region: a disc each."""
    dent, region = np.zeros(len(V)), np.zeros(len(V), dtype=bool)
    for c in centres:
        c = np.asarray(c, dtype=float) * AXES / np.linalg.norm(c)
        d = np.linalg.norm(V - c, axis=1)
        dent += depth * np.clip(1 - (d / width) ** 2, 0, None) ** 3
        region |= d < 1.6 * width
    return V - dent[:, None] * normals, region


def off_ellipsoid(X, region):
    """RMS distance of the region's points to the ellipsoid (to first order)."""
    P = X[region]
    f = np.sum((P / AXES) ** 2, axis=1) - 1.0
    return float(np.sqrt(np.mean((f / np.linalg.norm(2 * P / AXES ** 2, axis=1)) ** 2)))


def error(truth, X, region):
    """RMS distance to the truth in the region."""
    return float(np.sqrt(np.mean(np.sum((X - truth)[region] ** 2, axis=1))))


def test_two_separate_dents_in_one_region_of_a_closed_surface_are_both_pulled():
    # Each part's cut-out surroundings once looked like the two rims of a band, and the
    # loft was built with empty rims (NaN); now neither part is taken for a band.
    truth, F, normals = closed_ellipsoid()
    dented, region = two_dents(truth, normals, [(1, 0.2, 0.1), (-0.3, 1, -0.2)])
    X = pull(dented, F, region)
    assert np.isfinite(X).all()
    patch = DentPatch(dented, F, region)
    parts = region_parts(patch.faces, patch.free)
    assert len(parts) == 2
    for part in parts:
        assert annulus_sides(patch.faces, part) is None
        assert validated_fill(patch.V[patch.vertices], patch.faces, part)[0] != "loft"
        mask = np.zeros(len(truth), dtype=bool)
        mask[patch.vertices[part]] = True
        assert off_ellipsoid(X, mask) < 0.6 * off_ellipsoid(dented, mask)


def test_a_band_next_to_a_patch_is_pulled_as_each_would_be_alone():
    truth, dented, F, band = squeezed_limb()
    # A pit on the same limb, far enough up that no ring of one part reaches the other.
    axis = np.linalg.svd(truth - truth.mean(axis=0))[2][0]
    height = (truth - truth.mean(axis=0)) @ axis
    pit_centre = np.argmin(np.abs(height - 0.8 * height.max()))
    d = np.linalg.norm(truth - truth[pit_centre], axis=1)
    pit = d < 0.12
    normal = truth - truth.mean(axis=0)
    normal -= np.outer(normal @ axis, axis)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    both = dented - (0.03 * np.clip(1 - (d / 0.08) ** 2, 0, None) ** 3)[:, None] * normal
    assert not (pit & band).any()
    X = pull(both, F, band | pit)
    # The band is lofted round again (a fill would leave half the squeeze, see test_dent).
    np.testing.assert_allclose(X[band], pull(both, F, band)[band], atol=1e-9)
    assert error(truth, X, band) < 0.05 * error(truth, dented, band)
    assert error(truth, X, pit) < 0.5 * error(truth, both, pit)


def test_the_biharmonic_method_is_the_whole_mesh_biharmonic_fill():
    truth, F, normals = closed_ellipsoid(800)
    dented, region = two_dents(truth, normals, [(1, 0, 0)])
    np.testing.assert_allclose(pull(dented, F, region, method="biharmonic"),
                               biharmonic_reference(dented, F, region), atol=1e-10)


def test_voronoi_mass_gives_an_obtuse_corner_half_its_triangle():
    V = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-2.0, -2.0, 0.0]])
    right = mass_matrix(V, np.array([[0, 1, 2]]), "voronoi").diagonal()
    np.testing.assert_allclose(right[:3], [0.25, 0.125, 0.125])
    obtuse = mass_matrix(V, np.array([[0, 1, 3]]), "voronoi").diagonal()
    # Corner 0 has the angle of 135 degrees in the triangle (0, 1, 3), whose area is 1.
    np.testing.assert_allclose(obtuse[[0, 1, 3]], [0.5, 0.25, 0.25])


def test_a_region_covering_a_whole_closed_surface_is_a_clear_error():
    V, F, _ = closed_ellipsoid(200)
    # Two separate ellipsoids; the region is all of the first one.
    V2, F2 = np.vstack([V, V + [10.0, 0.0, 0.0]]), np.vstack([F, F + len(V)])
    region = np.arange(len(V2)) < len(V)
    for method in ("fair", "biharmonic"):
        with pytest.raises(PaloozaError, match="whole closed piece"):
            pull(V2, F2, region, method=method)


def test_fixed_surroundings_in_two_pieces_that_are_no_limb_are_no_loft():
    # The dented belly's three dents as one region: what is fixed falls into two pieces,
    # but the coordinate between them barely changes, so there is no limb to loft (it
    # once asked for petabytes of knots).
    case = belly()
    patch = DentPatch(case.dented, case.F, case.region)
    V, F, free = patch.V[patch.vertices], patch.faces, patch.free
    assert annulus_sides(F, free) is not None
    assert not LoftBase(V, F, free, 3).applies


def test_a_pit_at_the_tip_of_an_ellipsoid_comes_back_onto_it():
    # The biharmonic fill ends farther off the ellipsoid than the dent (it flattens the
    # tip); an ellipsoid is a quadric, which the quadric base fits whatever its mesh.
    V, F, normals = closed_ellipsoid()
    dented, region = two_dents(V, normals, [[0.0, 0.0, 1.0]])
    X = QuadricBase(dented, F, region, 3)(dented)
    moved = np.abs(X - dented).max(axis=1) > 0
    assert region.sum() < moved.sum() < len(V)
    biharmonic = off_ellipsoid(pull(dented, F, region, method="biharmonic"), region)
    assert biharmonic > off_ellipsoid(dented, region)
    assert validated_fill(dented, F, region)[0] == "quadric"
    assert off_ellipsoid(pull(dented, F, region), region) < 0.1 * biharmonic


def test_the_pull_does_not_depend_on_the_faces_winding():
    V, F, normals = closed_ellipsoid()
    dented, region = two_dents(V, normals, [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    scrambled = F.copy()
    flip = np.random.default_rng(5).random(len(F)) < 0.5
    scrambled[flip] = scrambled[flip][:, ::-1]
    np.testing.assert_allclose(pull(dented, scrambled, region), pull(dented, F, region),
                               rtol=0, atol=1e-9)


def grid_plane(n=41):
    """A flat n-by-n grid over [-1, 1]^2: (positions, faces, x, y)."""
    x, y = (c.ravel() for c in np.meshgrid(np.linspace(-1, 1, n), np.linspace(-1, 1, n)))
    return np.c_[x, y, 0 * x], grid_faces(n, n), x, y


def test_a_plane_creased_into_its_rings_keeps_the_biharmonic_fill():
    # The crease runs past the region's ends, so the rings are dented there, and a base
    # fitted to them validated below the margin at every hole size; on the family such
    # a base ended worse than the biharmonic fill, which restores a plane exactly.
    truth, F, x, y = grid_plane()
    crease = 0.5 * np.exp(-(x / 0.08) ** 2) * np.clip(1 - (y / 0.65) ** 2, 0, None) ** 2
    dented, region = truth - np.c_[0 * x, 0 * x, crease], (np.abs(x) < 0.4) & (np.abs(y) < 0.6)
    for band in (2, 3, 4):
        scores = validation_scores(dented, F, region, band)
        best = min(score.distance for c, score in scores.items() if c[0])
        assert best < MARGIN * scores[None, 2].distance
    assert flat_surroundings(dented, F, region)
    assert validated_fill(dented, F, region) == (None, 2)
    np.testing.assert_allclose(pull(dented, F, region),
                               pull(dented, F, region, method="biharmonic"), rtol=0, atol=1e-13)


def test_a_trough_running_far_into_the_rings_leaves_them_flat():
    # On the family such troughs bent the rings' least-squares plane (their RMS distance
    # from it up to 0.36 of the dent's move, here 0.57), a base fitted to the bent rings
    # won and ended up to 1.08 times the biharmonic error. The plane fitted to the half
    # of the rings nearest it leaves the trough out.
    truth, F, x, y = grid_plane()
    trough = 0.3 * np.exp(-(y / 0.1) ** 2) * np.clip(1 - (x / 0.9) ** 2, 0, None) ** 2
    dented, region = truth - np.c_[0 * x, 0 * x, trough], (np.abs(x) < 0.45) & (np.abs(y) < 0.3)
    ring = np.any(rings(adjacency(F, len(x)), region, 3), axis=0)
    P = dented[ring] - dented[ring].mean(axis=0)
    least_squares = np.sqrt(np.mean((P @ np.linalg.svd(P, full_matrices=False)[2][-1]) ** 2))
    move = np.sqrt(np.mean(np.sum((pull(dented, F, region, method="biharmonic")
                                   - dented)[region] ** 2, axis=1)))
    assert least_squares > 10 * FLAT * move
    assert flat_surroundings(dented, F, region)
    np.testing.assert_allclose(pull(dented, F, region),
                               pull(dented, F, region, method="biharmonic"), rtol=0, atol=1e-13)

def test_a_curved_surface_is_not_taken_for_flat():
    truth, dented, F, region = dented_sphere_patch()
    assert not flat_surroundings(dented, F, region)
    assert validated_fill(dented, F, region)[0] is not None


def test_parts_left_to_the_safe_fill_are_filled_in_one_solve():
    # Two pits whose regions lie one ring apart: filled one after the other, each sees
    # the other's dent within its two rings and stays off the plane; filled together
    # they are the whole region's biharmonic fill, the plane.
    truth, F, x, y = grid_plane()
    r = np.hypot(np.abs(x) - 0.23, y)
    pits = 0.1 * np.clip(1 - (r / 0.2) ** 2, 0, None) ** 3
    dented, region = truth - np.c_[0 * x, 0 * x, pits], r < 0.2
    parts = region_parts(F, region)
    assert len(parts) == 2
    assert all(validated_fill(dented, F, part) == (None, 2) for part in parts)
    in_turn = dented
    for part in parts:
        in_turn = PolyharmonicFill(in_turn, F, part, 2)(in_turn)
    assert np.abs(in_turn[:, 2]).max() > 1e-5
    X = pull(dented, F, region)
    assert np.abs(X[:, 2]).max() < 1e-12
    whole = PolyharmonicFill(dented, F, region, 2)(dented)
    np.testing.assert_allclose(X, whole, rtol=0, atol=1e-13)


def test_dents_whose_rings_meet_are_validated_and_filled_as_one_part():
    # Two pits on a sphere a few rings apart: each part's rings hold the other's dent,
    # so apart no base validated and both fell back to the biharmonic fill.
    n = 41
    lon, lat = (c.ravel() for c in np.meshgrid(np.linspace(-0.87, 0.87, n),
                                               np.linspace(-0.87, 0.87, n)))
    truth = np.c_[np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)]
    F = grid_faces(n, n)
    r = np.hypot(np.abs(lon) - 0.2, lat)
    pits = 0.08 * np.clip(1 - (r / 0.18) ** 2, 0, None) ** 3
    dented, region = truth * (1 - pits)[:, None], r < 0.18
    assert len(region_parts(F, region)) == 2
    (part,) = region_parts(F, region, reach=3)
    np.testing.assert_array_equal(part, region)
    assert validated_fill(dented, F, part)[0] == "torus"  # a sphere's: R = 0

    def off_sphere(X):
        return np.sqrt(np.mean((np.linalg.norm(X[region], axis=1) - 1) ** 2))
    fill = pull(dented, F, region, method="biharmonic")
    assert off_sphere(pull(dented, F, region)) < 0.01 * off_sphere(fill)


def saddle_distance(P, a=0.35):
    """Distance of the points P to the saddle z = a (x^2 - y^2) (closest points by Newton's
    method on the squared distance, from the points' own x, y)."""
    u, v = P[:, 0].copy(), P[:, 1].copy()
    for _ in range(20):
        f = a * (u * u - v * v) - P[:, 2]
        fu, fv = 2 * a * u, -2 * a * v
        gu, gv = u - P[:, 0] + f * fu, v - P[:, 1] + f * fv
        huu, hvv, huv = 1 + fu * fu + 2 * a * f, 1 + fv * fv - 2 * a * f, fu * fv
        det = huu * hvv - huv * huv
        u, v = u - (hvv * gu - huv * gv) / det, v - (huu * gv - huv * gu) / det
    return np.linalg.norm(P - np.c_[u, v, a * (u * u - v * v)], axis=1)


def test_a_region_two_rings_from_the_border_is_validated_as_near_it():
    # Left-out rings that ran up to the border left the safe fill one fixed ring there
    # (the region's fill has two), so it validated far worse than the bases, and the
    # triharmonic fill over the cubic that won ended 3 to 8 times the biharmonic error.
    nx, ny, a = 39, 38, 0.35
    x, y = (c.ravel() for c in np.meshgrid(np.linspace(-1, 1, nx), np.linspace(-1, 1, ny)))
    truth, F = np.c_[x, y, a * (x * x - y * y)], grid_faces(nx, ny)
    normals = np.c_[-2 * a * x, 2 * a * y, np.ones_like(x)]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    pits = 0.2 * np.clip(1 - (np.hypot(x + 0.42, y + 0.46) / 0.2) ** 2, 0, None) ** 3 \
        + 0.12 * np.clip(1 - (np.hypot(x + 0.2, y + 0.5) / 0.15) ** 2, 0, None) ** 3
    dented = truth - pits[:, None] * normals
    # A disc in the corner, cut two rings short of both borders.
    region = (np.hypot(x + 0.35, y + 0.4) < 0.62) & (x > -1 + 1.5 * 2 / 38) \
        & (y > -1 + 1.5 * 2 / 37)
    first, second = rings(adjacency(F, len(x)), region, 2)
    border = border_vertices(F, len(x))
    assert not border[first].any() and border[second].any()

    def off(X):
        return np.sqrt(np.mean(saddle_distance(X[region]) ** 2))
    assert off(pull(dented, F, region)) < 0.5 * off(pull(dented, F, region, method="biharmonic"))


def ellipsoid_patch_pit(centre, n=41):
    """An ellipsoid patch over 2.4 by 1.8 radians of longitude and latitude (its open
    border at longitude +-1.2) with a Gaussian pit pressed in along the normals at
    longitude ``centre``: (dented, faces, r2), r2 the squared distance from the pit's
    centre in pit widths."""
    lon, lat = (c.ravel() for c in np.meshgrid(np.linspace(-1.2, 1.2, n),
                                                np.linspace(-0.9, 0.9, n)))
    V = np.c_[np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)] * AXES
    normals = V / AXES ** 2
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    r2 = ((lon - centre) ** 2 + lat ** 2) / 0.15 ** 2
    return V - (0.05 * np.exp(-r2))[:, None] * normals, grid_faces(n, n), r2


def test_the_quadric_fitted_at_the_border_is_as_close_as_in_the_middle():
    # A border vertex's normal sees the faces on one side only; fitted with the rings'
    # other normals it tilted the quadric, 1.1 times farther from the ellipsoid than
    # the same pit's fit in the middle of the patch.
    def base_off(centre):
        dented, F, r2 = ellipsoid_patch_pit(centre)
        return off_ellipsoid(QuadricBase(dented, F, r2 < 4, 3)(dented), r2 < 4)
    # The pit at 0.9 lies one ring from the border at 1.2.
    assert base_off(0.9) < base_off(0.0)


def test_a_dent_reaching_the_open_border_falls_back_to_the_safe_fill():
    # No left-out ring lies beyond the open border, so no score sees a dent that reaches
    # it. On the family such parts (sliver spheres and ellipsoids) validated a quadric
    # at 0.03 to 0.2 of the safe fill and ended up to 1.37 times its error; here the
    # cubic and the quadric validate below the margin, and both are off the border.
    dented, F, r2 = ellipsoid_patch_pit(1.2)
    region = (r2 < 4) & ~border_vertices(F, len(r2))
    scores = validation_scores(dented, F, region)
    for name in ("cubic", "quadric"):
        assert scores[name, 2].distance < MARGIN * scores[None, 2].distance
        assert dented_border(dented, F, region, name)
    assert validated_fill(dented, F, region) == (None, 2)
    np.testing.assert_allclose(pull(dented, F, region),
                               pull(dented, F, region, method="biharmonic"), rtol=0, atol=1e-13)
    # One ring in from the border, the border is not dented and the quadric wins.
    dented, F, r2 = ellipsoid_patch_pit(0.9)
    assert not dented_border(dented, F, r2 < 4, "quadric")
    assert validated_fill(dented, F, r2 < 4)[0] == "quadric"


def test_the_regions_own_border_vertices_move_onto_the_winning_base():
    # The same pit on the border, with the region taking the border's vertices: they are
    # dented with it. No fill can move them (nothing lies beyond them), but a base can:
    # where the fill with them held falls back, the selection is made again with no
    # base fitted on them, and the winner moves them onto it (the offset fill takes
    # them at offset 0). Held, they kept the dent there, the fill carried it inward,
    # and the default was the biharmonic fill.
    dented, F, r2 = ellipsoid_patch_pit(1.2)
    region = r2 < 4
    edge = region & border_vertices(F, len(r2))
    fair, safe = pull(dented, F, region), pull(dented, F, region, method="biharmonic")
    assert off_ellipsoid(fair, edge) < 0.25 * off_ellipsoid(dented, edge)
    assert off_ellipsoid(fair, region) < 0.3 * off_ellipsoid(safe, region)
    np.testing.assert_array_equal(safe[edge], dented[edge])
    np.testing.assert_array_equal(fair[~region], dented[~region])
    # Soft weights move them part of the way, as every other vertex.
    half = pull(dented, F, np.where(region, 0.5, 0.0))
    np.testing.assert_allclose(half[edge], 0.5 * (dented[edge] + fair[edge]), atol=1e-12)
    # Where the border is not dented (the pit one ring in), they keep their positions,
    # which are right, rather than take the base's, which is extrapolated.
    dented, F, r2 = ellipsoid_patch_pit(0.9)
    region = r2 < 5
    edge = region & border_vertices(F, len(r2))
    assert edge.any() and validated_fill(dented, F, region & ~edge)[0] == "quadric"
    np.testing.assert_array_equal(pull(dented, F, region)[edge], dented[edge])


def drawn_case(index, state, inc, uinteger, resolution=None, options=surfaces, has_uint32=1,
               posed=False):
    """Case ``index`` of the family (or, with ``options``, of those surfaces; with
    ``posed``, of the posed family), drawn from the PCG64 state (``state``, ``inc``,
    ``uinteger``, ``has_uint32``) that the generator had there (at ``resolution``
    vertices where the family draws it so)."""
    rng = np.random.default_rng()
    rng.bit_generator.state = {"bit_generator": "PCG64", "has_uint32": has_uint32,
                               "uinteger": uinteger, "state": {"state": state, "inc": inc}}
    return make_case(index, rng, posed=posed, resolution=resolution, options=options)


def the_part(case):
    """(patch, V, F, part): the case's dent patch, its positions and triangles, and the
    region's one part there."""
    patch = DentPatch(case.dented, case.faces, case.region)
    V, F = patch.V[patch.vertices], patch.faces
    (part,) = region_parts(F, patch.free, 3)
    return patch, V, F, part


def pull_over_biharmonic(case):
    """The default's RMS distance to the truth over the region, over the biharmonic
    fill's."""
    def off(X):
        return np.sqrt(np.mean(case.distance(X)[case.region] ** 2))
    fill = pull(case.dented, case.faces, case.region, method="biharmonic")
    return off(pull(case.dented, case.faces, case.region)) / off(fill)


def test_a_loft_with_a_knot_short_of_samples_is_no_candidate():
    # Seed 18's "038 bumpy plane, slivers, crease" of the family (drawn from the state
    # its generator had there): fitted around the region and its border vertices, the
    # loft's local quadratic fit had a knot whose samples lie at fewer than three
    # values of the coordinate along the band, and inverting its moments raised
    # numpy's LinAlgError out of pull. Such a loft does not apply.
    case = drawn_case(38, 45299872174999482075922049718480961471,
                      61103650459218955061752147258824541677, 2492848791)
    assert case.name == "038 bumpy plane, slivers, crease"
    assert pull_over_biharmonic(case) <= 1.0


def test_a_winner_off_the_dented_border_gives_way_to_the_next():
    # Seed 11's "017 bent tube, grid, trough v" (drawn from the state its generator had
    # there): a trough along the tube from its open end to the bend. The torus
    # validates best, but the open border next to the region is off it (the tube is
    # straight there); the curvature fill, which also wins, is not, and it is taken.
    case = drawn_case(17, 279602185648630069815518947341476572027,
                      7937318808080196428804369945471644491, 444426734)
    assert case.name == "017 bent tube, grid, trough v"
    _, V, F, part = the_part(case)
    assert dented_border(V, F, part, "torus") and not dented_border(V, F, part, "curvature")
    assert validated_fill(V, F, part) == ("curvature", 0)
    assert pull_over_biharmonic(case) < 0.5


def test_the_regions_own_dented_border_goes_onto_the_best_winner_before_the_next_one():
    # Seed 21's "013 ellipsoid, mixed, trough v": the quadric validates best but the
    # border next to the part is off it; that border is the region's own, so the
    # quadric moves it onto itself (0.04 of the biharmonic fill's error) rather than
    # the curvature fill, the next winner, being taken with it held (0.3).
    case = drawn_case(13, 259881673430283309019626792273228427707,
                      309141390015141504862174807861076180645, 3613861697)
    assert case.name == "013 ellipsoid, mixed, trough v"
    patch, V, F, part = the_part(case)
    assert validated_fill(V, F, part) == ("curvature", 0)
    edge = rings(adjacency(F, len(V)), part, 1)[0] & patch.edge
    (name, _), moved = border_fill(V, F, part, edge)
    assert name == "quadric" and moved.any()
    assert pull_over_biharmonic(case) < 0.1


def test_a_winner_whose_base_does_not_fit_the_regions_own_rings_gives_way():
    # Seed 24's "015 cylinder, slivers, trough v": the torus of each left-out hole's
    # rings is a near-cylinder within its bound on the radii, and ties the quadric; on
    # the region's own rings it is past the bound, so no torus applies there (the pull
    # fell back to the biharmonic fill). The quadric, exact on a cylinder, is taken.
    case = drawn_case(15, 171420984714238363387388262733079265572,
                      14503878986101793044376121114264460843, 2776655875)
    assert case.name == "015 cylinder, slivers, trough v"
    _, V, F, part = the_part(case)
    assert ranked_winners(V, F, part)[0] == ("torus", 3)
    assert not BASES["torus"](V, F, part, 3).applies
    assert validated_fill(V, F, part)[0] == "quadric"
    assert pull_over_biharmonic(case) < 0.05


def test_a_base_that_validates_on_the_safe_fills_slide_alone_is_no_winner():
    # Seed 25's "007 bent tube, jittered, pit" (100,000 vertices, the pit across the end
    # of the bend, where no base is exact): the biharmonic fill of each left-out hole
    # slides the jittered vertices along the tube, and nearly all of its distance from the
    # rings' positions is that slide. The torus validated at 0.06 of it and ended 1.24
    # times its error (a slide costs nothing in distance to the surface); along the
    # rings' normals it does worse than the safe fill at one hole size, so it loses.
    case = drawn_case(7, 262177858878950555839187431489471964294,
                      120305887896181029801191909598680865455, 1876077853, 100_000)
    assert case.name == "007 bent tube, jittered, pit"
    _, V, F, part = the_part(case)
    scores = [validation_scores(V, F, part, band) for band in (2, 3, 4)]
    distance = [s["torus", 2].distance / s[None, 2].distance for s in scores]
    along = [s["torus", 2].along / s[None, 2].along for s in scores]
    assert max(distance) < MARGIN and max(along) > 1.0
    assert validated_fill(V, F, part) == (None, 2)
    fill = PolyharmonicFill(V, F, part, 2)
    base = BASES["torus"](V, F, part, 3, fill=fill)(V)

    def off(X):
        return np.sqrt(np.mean(case.distance(X[part]) ** 2))
    assert off(base + fill(V - base)) > 1.1 * off(fill(V))


def test_the_one_ring_hole_sees_a_dent_running_past_the_region():
    # Held-out seed 11's "048 wavy plane, mixed, past the edge" (a surface the default
    # was not written for): the dent runs past the region into its rings. At two to four
    # rings the fills over the cubic, the quadric and the torus scored 0.06 to 0.35 of
    # the safe fill, and the cubic's ended 1.65 times the biharmonic error; at one ring
    # (the left-out ring next to the region) they scored 1.5 to 1.6, as they ended. The
    # curvature fill, whose fit needs room and is not scored there, wins.
    case = drawn_case(48, 184534110506408680961269351047841939252,
                      7937318808080196428804369945471644491, 3896456964,
                      options=held_out_surfaces)
    assert case.name == "048 wavy plane, mixed, past the edge"
    _, V, F, part = the_part(case)
    assert validated_fill(V, F, part, bands=(2, 3, 4)) == ("cubic", 3)
    one = validation_scores(V, F, part, 1)
    for name in ("cubic", "quadric", "torus"):
        assert one[name, 3].distance > 1.5 * one[None, 2].distance
    assert validated_fill(V, F, part) == ("curvature", 0)
    assert pull_over_biharmonic(case) < 0.5


def test_a_base_whose_fit_needs_room_is_not_held_to_the_one_ring_hole():
    # Seed 11's "039 elbow" of the family: the loft fitted on the one ring around the
    # smallest hole misses the limb (over twice the safe fill's score, along the normals
    # too), and wins at three and four rings. Held to every size it lost, and the torus
    # that won instead ended 1.9 times the biharmonic error.
    case = elbow(1.5, 52.30633473789093, 610133764)
    case.faces = case.F
    _, V, F, part = the_part(case)
    one = validation_scores(V, F, part, 1)
    assert one["loft", 2].along > 2 * one[None, 2].along
    assert validated_fill(V, F, part) == ("loft", 2)
    assert pull_over_biharmonic(case) < 0.1


def test_the_curvature_fill_near_its_margin_is_no_winner():
    # Seed 28's "027 bent tube, mixed, trough u" (1,517 vertices, drawn at stop 24 and
    # tuned on by none): the curvature fill scored 0.68 and 0.67 of the safe fill at
    # three and four rings, under its margin of 0.7 then, and ended 1.45 times the
    # biharmonic error (every candidate ends worse than the safe fill there).
    case = drawn_case(27, 286069998032440403286271291498543760840,
                      269188299403747573246441374543581625569, 402043120, has_uint32=0)
    assert case.name == "027 bent tube, mixed, trough u"
    _, V, F, part = the_part(case)
    ratios = sorted(validation_scores(V, F, part, band)["curvature", 0].distance
                    / validation_scores(V, F, part, band)[None, 2].distance
                    for band in (3, 4))
    assert MARGINS["curvature"] < ratios[0] < 0.7
    assert validated_fill(V, F, part) == (None, 2)
    assert pull_over_biharmonic(case) <= 1.0 + 1e-9


def test_border_vertices_off_a_base_that_misses_its_own_rings_stay():
    # Held-out seed 12's "021 lumpy sphere, mixed, trough v": the region takes 57
    # vertices of the open border, undented. The second selection's quadric lies 0.010
    # off them, a sixth of the dent, and 0.019 off the rings it is fitted on: the lumps
    # are off the quadric, not the border. Moved onto it they ended 1.5 times the
    # biharmonic error; held, the safe fill stays.
    case = drawn_case(21, 62822975068293612928529169971141839164,
                      141594020766391051164819261345714058667, 3969962805,
                      options=held_out_surfaces, has_uint32=0)
    assert case.name == "021 lumpy sphere, mixed, trough v"
    patch, V, F, part = the_part(case)
    edge = rings(adjacency(F, len(V)), part, 1)[0] & patch.edge
    assert edge.sum() > 50
    fill = PolyharmonicFill(V, F, part, 2)
    assert validated_fill(V, F, part, fill=fill, edge=edge) == ("quadric", 3)
    base = QuadricBase(V, F, part | edge, 3, fill=fill)
    off = np.linalg.norm(V - base(V), axis=1)
    ring = np.any(rings(adjacency(F, len(V)), part | edge, 3), axis=0) \
        & ~border_vertices(F, len(V))
    assert np.sqrt(np.mean(off[edge] ** 2)) < OFF_FIT * np.sqrt(np.mean(off[ring] ** 2))
    assert border_fill(V, F, part, edge, fill=fill)[1].sum() == 0
    assert pull_over_biharmonic(case) <= 1.0 + 1e-9


def test_a_strip_between_open_borders_is_no_band_for_the_loft():
    # Seed 32's "013 ellipsoid, grid, trough v" (drawn at the end of stop 25, tuned on by
    # no rule): the ellipsoid is open at its poles, and the region with the border
    # vertices it takes cuts its patch in two. Each side reaches the open border, so
    # the second selection's loft took it for a band around a limb, ranked it first,
    # and ended 2.4 times the biharmonic error. A rim that reaches an open border is
    # no loop: the quadric moves the border vertices instead.
    case = drawn_case(13, 160803887592082992816679129636242432507,
                      302235580631359622804948280511983440719, 401334849)
    assert case.name == "013 ellipsoid, grid, trough v"
    patch, V, F, part = the_part(case)
    edge = rings(adjacency(F, len(V)), part, 1)[0] & patch.edge
    assert annulus_sides(F, part | edge) is None
    (name, _), moved = border_fill(V, F, part, edge)
    assert name == "quadric" and moved.any()
    assert pull_over_biharmonic(case) < 0.1


def test_the_rest_mode_does_not_take_order_3_where_a_dent_in_the_first_ring_swells_it():
    # Posed seed 12's "013 ellipsoid, slivers, trough v, bend": the trough reaches the
    # region's first ring (23% of its depth there). Order 3 validated better on the
    # rings (0.50 of order 2's miss), but from the dented ring it filled the large
    # sliver region 3.4 times farther from the truth than the dent itself was; it moves
    # the part 3.6 times as far as order 2 when that ring is left out, so order 2 is
    # taken. The region is the case's short of the ellipsoid's open pole, as the rest
    # mode pulled it then. With the region's border vertices there moved as well (as
    # it pulls them now), the rule still takes order 2, which ends 2.9 times farther
    # than order 3 would: a cost of the rule, set down in docs/benchmarks.md. On the
    # region short of the border, order 3 ends 6 times the biharmonic fill's error and
    # order 2 0.62 of it with the quadratic map; with the cubic map, which the degree
    # rule picks here, 0.75 (a cost of that rule).
    case = drawn_case(13, 305304392792407639337643551495285287774,
                      141594020766391051164819261345714058667, 3324380166, has_uint32=0,
                      posed=True)
    assert case.name == "013 ellipsoid, slivers, trough v, bend"
    border = border_vertices(triangulate(case.faces), len(case.dented))
    assert (case.region & border).sum() > 100
    case.region = case.region & ~border
    kept, mush, free = rest_mode_errors(case)
    quadratic = RestFill(case.rest, triangulate(case.faces), case.region, case.dented,
                         degree=2)(case.dented)
    assert np.sqrt(np.mean(case.distance(quadratic)[case.region] ** 2)) < 0.7 * free
    assert kept < 0.8 * free
    assert kept < 0.5 * min(mush, np.sqrt(np.mean(case.distance(case.dented)[case.region] ** 2)))


def test_the_rest_mode_takes_order_3_where_it_validates_better_and_is_as_steady():
    # Posed seed 12's "032 sphere, quads, crease, twist": order 3 validated at 0.57 of
    # order 2's miss and moves the part 0.66 times as far when the first ring is left
    # out; it ends a quarter of order 2's error, which was 1.46 times Delta Mush's.
    case = drawn_case(32, 26907134318374986936610580316673870990,
                      141594020766391051164819261345714058667, 625054527, has_uint32=0,
                      posed=True)
    assert case.name == "032 sphere, quads, crease, twist"
    kept, mush, free = rest_mode_errors(case)
    assert kept < 0.5 * mush < 0.5 * free


def test_the_rest_mode_tapers_a_dent_that_reaches_only_the_first_ring():
    # Posed seed 13's "068 bumpy plane, quads, past the edge, twist": the dent runs into
    # the first ring only; over both near rings the second's clean miss diluted the test
    # (0.82 of the miss with the dent's sign), and the fill from the rings carried the
    # dent's slope in: twice Delta Mush's error. Read on the first ring, it is tapered.
    case = drawn_case(68, 254723586916017701004997020818865149583,
                      317612346296202158696945144441957901887, 3425140684, posed=True)
    assert case.name == "068 bumpy plane, quads, past the edge, twist"
    kept, mush, free = rest_mode_errors(case, (5, 20, 100, 500, 2000))
    assert kept < 0.75 * mush < 0.1 * free


def test_the_rest_modes_tapered_fill_takes_the_parts_order():
    # Posed seed 15's "020 plane, delaunay, trough u, squash": the trough reaches the
    # first ring, so the part is tapered; order 2 is the part's order (order 3 validates
    # at 3.2 times its miss), and the tapered fill's order 3 from beyond the near rings
    # ended at twice the biharmonic fill's error.
    case = drawn_case(20, 259712780768249853267959588042065221453,
                      168635386100685449938534718985723470245, 1653254811, has_uint32=0,
                      posed=True)
    assert case.name == "020 plane, delaunay, trough u, squash"
    kept, mush, free = rest_mode_errors(case, (5, 20, 100, 500, 2000))
    assert kept < min(mush, 0.75 * free)


def rest_mode_errors(case, counts=(5, 20, 100, 500)):
    """RMS distances to the truth over the region: the rest mode's, Delta Mush's at its
    best of ``counts`` iterations, and the rest-free biharmonic fill's."""
    def error(X):
        return np.sqrt(np.mean(case.distance(X)[case.region] ** 2))

    args = case.dented, case.faces, case.region
    mush = min(error(pull(*args, method="deltamush", iterations=k, rest=case.rest))
               for k in counts)
    return (error(pull(*args, rest=case.rest)), mush, error(pull(*args, method="biharmonic")))
