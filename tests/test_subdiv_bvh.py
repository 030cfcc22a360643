"""The BVH finds exactly the boxes a brute-force scan finds, for ranges and rays."""

import numpy as np
import pytest

from palooza.subdiv.bvh import BVH, box_distance2, inverse_directions, ray_box_interval


def random_boxes(n, seed=0, size=0.8):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0.0, 10.0, size=(n, 3))
    return lo, lo + rng.uniform(0.0, size, size=(n, 3))


def pairs(q, items):
    return sorted(set(zip(q.tolist(), items.tolist(), strict=True)))


@pytest.mark.parametrize("n", [1, 2, 7, 300])
def test_range_search_matches_brute_force_for_any_box_count(n):
    lo, hi = random_boxes(n, n)
    bvh = BVH(lo, hi)
    x = np.random.default_rng(1).uniform(-1.0, 11.0, size=(50, 3))
    radius2 = 1.5**2
    q, leaf = bvh.descend(lambda q, a, b: box_distance2(x[q], None, a, b) <= radius2,
                          np.arange(len(x)))
    qq, ii = np.meshgrid(np.arange(len(x)), np.arange(n), indexing="ij")
    brute = box_distance2(np.repeat(x, n, 0), None, np.tile(lo, (len(x), 1)),
                          np.tile(hi, (len(x), 1))) <= radius2
    assert pairs(q, bvh.order[leaf]) == pairs(qq.ravel()[brute], ii.ravel()[brute])


def test_ray_search_matches_brute_force_including_axis_parallel_rays():
    lo, hi = random_boxes(200, size=3.0)
    lo[:10, 0] = 5.0  # rays start exactly in some slabs' planes
    bvh = BVH(lo, hi)
    rng = np.random.default_rng(2)
    o = rng.uniform(0.0, 10.0, size=(60, 3))
    o[:20, 0] = 5.0
    d = rng.normal(size=(60, 3))
    d[:30, 1:] = 0.0  # along x only
    inv = inverse_directions(d)

    def hits(q, a, b):
        entry, exit_ = ray_box_interval(o[q], inv[q], a, b)
        return (entry <= exit_) & (exit_ >= 0.0)

    q, leaf = bvh.descend(hits, np.arange(len(o)))
    qq, ii = np.meshgrid(np.arange(len(o)), np.arange(len(lo)), indexing="ij")
    brute = hits(qq.ravel(), lo[ii.ravel()], hi[ii.ravel()])
    assert brute.sum() > 30
    assert pairs(q, bvh.order[leaf]) == pairs(qq.ravel()[brute], ii.ravel()[brute])


def test_a_ray_in_a_box_face_plane_enters_the_box():
    entry, exit_ = ray_box_interval(np.array([[0.0, 0.0, 5.0]]),
                                    inverse_directions(np.array([[0.0, 0.0, -1.0]])),
                                    np.array([[0.0, 0.0, 0.0]]), np.array([[1.0, 1.0, 1.0]]))
    assert entry[0] == 4.0 and exit_[0] == 5.0


@pytest.mark.parametrize("n", [1, 2, 7, 300])
def test_overlaps_match_brute_force_including_touching_and_empty_boxes(n):
    lo, hi = random_boxes(n, n)
    bvh = BVH(lo, hi)
    q_lo, q_hi = random_boxes(40, 7, size=2.0)
    q_lo[0], q_hi[0] = hi[0], hi[0] + 1.0  # touches item 0 at a corner
    q_lo[1], q_hi[1] = np.inf, -np.inf  # empty: overlaps nothing
    q, leaf = bvh.overlaps(q_lo, q_hi)
    qq, ii = np.meshgrid(np.arange(len(q_lo)), np.arange(n), indexing="ij")
    brute = np.all((lo[ii] <= q_hi[qq]) & (q_lo[qq] <= hi[ii]), axis=2)
    assert brute[0, 0] and not brute[1].any()
    assert pairs(q, bvh.order[leaf]) == pairs(qq[brute], ii[brute])
