"""The BVH finds exactly the boxes a brute-force scan finds; the ray slab test is exact."""

import numpy as np
import pytest

from palooza.subdiv.bvh import BVH, inverse_directions, ray_box_interval


def random_boxes(n, seed=0, size=0.8):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0.0, 10.0, size=(n, 3))
    return lo, lo + rng.uniform(0.0, size, size=(n, 3))


def pairs(q, items):
    return sorted(set(zip(q.tolist(), items.tolist(), strict=True)))


def test_axis_parallel_rays_hit_exactly_the_boxes_across_their_line():
    lo, hi = random_boxes(200, size=3.0)
    rng = np.random.default_rng(2)
    o = rng.uniform(0.0, 10.0, size=(60, 3))
    o[:10, 1] = lo[:10, 1]  # some rays run in a box's face plane
    d = np.tile([1.0, 0.0, 0.0], (60, 1))
    qq, ii = (a.ravel() for a in np.meshgrid(np.arange(60), np.arange(200), indexing="ij"))
    entry, exit_ = ray_box_interval(o[qq], inverse_directions(d)[qq], lo[ii], hi[ii])
    across = np.all((lo[ii, 1:] <= o[qq, 1:]) & (o[qq, 1:] <= hi[ii, 1:]), axis=1)
    assert across.sum() > 30
    np.testing.assert_array_equal(entry <= exit_, across)
    np.testing.assert_allclose(entry[across], lo[ii[across], 0] - o[qq[across], 0])
    np.testing.assert_allclose(exit_[across], hi[ii[across], 0] - o[qq[across], 0])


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
