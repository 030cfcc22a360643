"""Feature-adaptive Catmull-Clark refinement producing stencils (OpenSubdiv's Far layer).

Each level is a (partial) quad mesh whose points are sparse stencils over the base
points. Only faces near irregular features (extraordinary vertices, semi-sharp creases
and corners, irregular sharp features, non-quads) are refined, as in OpenSubdiv's
``TopologyRefiner::RefineAdaptive``; regular faces stop and become B-spline patches.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from palooza.subdiv.rules import (
    CORNER,
    CREASE,
    SHARPNESS_INFINITE,
    decay,
    edge_masks,
    fractional_weight,
    vertex_masks,
    vertex_rule,
)
from palooza.subdiv.topology import Topology, build_topology

Mask = NDArray[np.bool_]

SMOOTH_TRIANGLE_WEIGHT = 0.470  # Sdc's "smooth triangle" face weight in edge masks
_CORNER_OFFSETS = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)


@dataclass(frozen=True)
class Level:
    """One refinement level: topology, sharpness, and points as base-point stencils.

    topo: half-edge :class:`Topology`; edge_sharpness (E,), vertex_sharpness (V,);
    stencil: (V, n_base) sparse, level points = ``stencil @ base points``;
    valid: (V,) the point is exact (its whole subdivision mask lay inside the level);
    true_boundary: (E,) a boundary of the surface (not the rim of the refined region);
    ptex, depth, origin: per face its ptex face, quadtree depth and ptex (u, v) corner
    (faces are ordered so their first vertex sits at ``origin`` and the second along u);
    hole: (F,) no limit surface; target: (F,) still to be covered by patches.
    smooth_triangles: apply the "smooth triangle" edge rule (base level only).
    """

    topo: Topology
    edge_sharpness: np.ndarray
    vertex_sharpness: np.ndarray
    stencil: sp.csr_matrix
    valid: np.ndarray
    true_boundary: np.ndarray
    ptex: np.ndarray
    depth: np.ndarray
    origin: np.ndarray
    hole: np.ndarray
    target: np.ndarray
    smooth_triangles: bool = False


def vertex_regular(level: Level) -> Mask:
    """(V,) vertices around which a quad is a regular B-spline patch (Vtr's tags).

    Irregular: extraordinary valence, an incident non-quad face (Vtr's
    ``_incidIrregFace``: the 4x4 patch around a quad there does not exist), semi-sharp
    vertex or incident semi-sharp edge, and inf-sharp features other than a straight
    crease (a boundary or an interior pair of opposite inf-sharp edges) or a corner
    whose edges are all inf-sharp.
    """
    t = level.topo
    nv = t.n_vertices
    nf, ne = t.vertex_faces(), t.vertex_edges()
    es, vs = level.edge_sharpness, level.vertex_sharpness
    ends = t.edges.ravel()
    inf_e = np.bincount(ends, np.repeat(es >= SHARPNESS_INFINITE, 2), minlength=nv)
    semi_e = np.bincount(ends, np.repeat((es > 0) & (es < SHARPNESS_INFINITE), 2), minlength=nv)
    boundary = np.bincount(ends, np.repeat(t.edge_faces == 1, 2), minlength=nv) > 0
    inf_v = vs >= SHARPNESS_INFINITE
    corner = (nf == 1) & (ne == 2) & inf_v
    xord = ~corner & np.where(boundary, nf != 2, nf != 4)
    inf_rule = vertex_rule(np.where(inf_v, vs, 0.0), inf_e)
    # an interior crease is regular when no face corner has both its edges inf-sharp
    h_inf = es[t.edge] >= SHARPNESS_INFINITE
    folded = np.bincount(t.vert, h_inf & h_inf[t.prev], minlength=nv) > 0
    crease_ok = ~xord & (boundary | ~folded)
    corner_ok = (inf_e == ne) & ((ne > 2) | inf_v)
    inf_regular = np.select([inf_e == 0, inf_rule == CREASE, inf_rule == CORNER],
                            [~inf_v, crease_ok, corner_ok], False)
    semi_v = (vs > 0) & ~inf_v
    non_quad = np.bincount(t.vert, t.counts[t.face] != 4, minlength=nv) > 0
    return ~xord & ~non_quad & inf_regular & ~semi_v & (semi_e == 0)


def face_regular(level: Level) -> Mask:
    """(F,) quads whose four vertices are all :func:`vertex_regular`."""
    t = level.topo
    reg = vertex_regular(level)
    bad = np.bincount(t.face, ~reg[t.vert], minlength=t.n_faces)
    return (t.counts == 4) & (bad == 0)


def grow(topo: Topology, faces: Mask, rings: int) -> Mask:
    """Faces within ``rings`` vertex-rings of the faces marked in ``faces``."""
    for _ in range(rings):
        verts = np.zeros(topo.n_vertices, dtype=bool)
        verts[topo.vert[faces[topo.face]]] = True
        faces = np.bincount(topo.face, verts[topo.vert], minlength=topo.n_faces) > 0
    return faces


def _face_points(t):
    """(F, V) sparse centroid mask of every face."""
    w = 1.0 / t.counts[t.face]
    return sp.csr_matrix((w, (t.face, t.vert)), shape=(t.n_faces, t.n_vertices))


def _edge_points(level, fmat, edges):
    """(len(edges), V) sparse edge-point masks of ``edges``: smooth, sharp, or their
    fractional blend (and Sdc's smooth-triangle weights where asked)."""
    t = level.topo
    ne = len(t.edges)
    w_end, w_face = edge_masks(level.edge_sharpness)
    if level.smooth_triangles:
        tri = t.counts[t.face] == 3
        fw = np.bincount(t.edge, np.where(tri, SMOOTH_TRIANGLE_WEIGHT, 0.25), minlength=ne) / 2
        has_tri = np.bincount(t.edge, tri, minlength=ne) > 0
        s = np.clip(level.edge_sharpness, 0.0, 1.0)
        w_end = np.where(has_tri, s * 0.5 + (1 - s) * (0.5 - fw), w_end)
        w_face = np.where(has_tri, (1 - s) * fw, w_face)
    boundary = t.edge_faces == 1
    w_end = np.where(boundary, 0.5, w_end)
    w_face = np.where(boundary, 0.0, w_face)
    row = np.full(ne, -1)
    row[edges] = np.arange(len(edges))
    n = len(edges)
    ev = sp.csr_matrix((np.repeat(w_end[edges], 2), (np.repeat(np.arange(n), 2),
                                                      t.edges[edges].ravel())),
                       shape=(n, t.n_vertices))
    h = np.flatnonzero(row[t.edge] >= 0)
    ef = sp.csr_matrix((w_face[t.edge[h]], (row[t.edge[h]], t.face[h])), shape=(n, t.n_faces))
    return ev + ef @ fmat


def _vertex_points(level, fmat, verts):
    """(len(verts), V) sparse vertex-point masks of ``verts``, blending parent and
    child rules where the rule changes as sharpness decays (Sdc
    ``ComputeVertexVertexMask``)."""
    t = level.topo
    nv = t.n_vertices
    valence = t.vertex_edges()
    ends, others = t.edges.ravel(), t.edges[:, ::-1].ravel()
    pe = np.repeat(level.edge_sharpness, 2)
    ce = decay(pe)
    pv, cv = level.vertex_sharpness, decay(level.vertex_sharpness)
    p_rule = vertex_rule(pv, np.bincount(ends, pe > 0, minlength=nv))
    c_rule = vertex_rule(cv, np.bincount(ends, ce > 0, minlength=nv))
    wp = np.where(p_rule == c_rule, 1.0, fractional_weight(pv, cv, pe, ce, ends))
    p_self, p_ring, p_face, p_crease = vertex_masks(p_rule, valence)
    c_self, c_ring, c_face, c_crease = vertex_masks(c_rule, valence)
    w_self = wp * p_self + (1 - wp) * c_self
    w_face = wp * p_face + (1 - wp) * c_face
    w_nbr = (wp[ends] * (p_ring[ends] + np.where(pe > 0, p_crease[ends], 0.0))
             + (1 - wp[ends]) * (c_ring[ends] + np.where(ce > 0, c_crease[ends], 0.0)))
    row = np.full(nv, -1)
    row[verts] = np.arange(len(verts))
    n = len(verts)
    pair = np.flatnonzero(row[ends] >= 0)
    h = np.flatnonzero(row[t.vert] >= 0)
    m = sp.csr_matrix((np.concatenate([w_self[verts], w_nbr[pair]]),
                       (np.concatenate([np.arange(n), row[ends[pair]]]),
                        np.concatenate([verts, others[pair]]))), shape=(n, nv))
    faces = sp.csr_matrix((w_face[t.vert[h]], (row[t.vert[h]], t.face[h])), shape=(n, t.n_faces))
    return m + faces @ fmat


@dataclass(frozen=True)
class Refinement:
    """What refining some faces of a level produces that does not depend on where
    the level sits (its points or ptex placement): reusable by an identical level.

    mask: (n_child_points, V) sparse subdivision masks; topo, edge_sharpness,
    vertex_sharpness, true_boundary, valid, target: of the child level; face, corner:
    (F_child,) parent face and corner of each child; quad: parent is a quad.
    """

    mask: sp.csr_matrix
    topo: Topology
    edge_sharpness: np.ndarray
    vertex_sharpness: np.ndarray
    true_boundary: np.ndarray
    valid: np.ndarray
    target: np.ndarray
    face: np.ndarray
    corner: np.ndarray
    quad: np.ndarray


def refinement(level: Level, keep: Mask, target: Mask) -> Refinement:
    """Refine the faces ``keep`` of ``level`` once (see :func:`subdivide`)."""
    t = level.topo
    fmat = _face_points(t)
    h = np.flatnonzero(keep[t.face])
    faces = np.flatnonzero(keep)
    edges = np.unique(t.edge[h])
    verts = np.unique(t.vert[h])
    nf, ne = len(faces), len(edges)
    fid = np.full(t.n_faces, -1)
    fid[faces] = np.arange(nf)
    eid = np.full(len(t.edges), -1)
    eid[edges] = nf + np.arange(ne)
    vid = np.full(t.n_vertices, -1)
    vid[verts] = nf + ne + np.arange(len(verts))
    mask = sp.vstack([fmat[faces], _edge_points(level, fmat, edges),
                      _vertex_points(level, fmat, verts)]).tocsr()

    # validity: exact inputs, and a mask built from a complete neighbourhood
    bad_support = (abs(mask) @ (~level.valid).astype(float)) > 0
    edge_ok = (t.edge_faces == 2) | level.true_boundary
    vert_ok = np.bincount(t.edges.ravel(), np.repeat(~edge_ok, 2), minlength=t.n_vertices) == 0
    complete = np.concatenate([np.ones(nf, bool), edge_ok[edges], vert_ok[verts]])

    # children: corner k of face f is [v_k, e_k, f, e_(k-1)] in the parent's turning sense
    f = t.face[h]
    k = h - t.offsets[f]
    quad = t.counts[f] == 4
    corners = np.stack([vid[t.vert[h]], eid[t.edge[h]], fid[f], eid[t.edge[t.prev[h]]]], 1)
    he_src = np.stack([t.edge[h], np.full_like(h, -1), np.full_like(h, -1), t.edge[t.prev[h]]], 1)
    # quads keep ptex orientation: the child's first vertex sits at its (u, v) corner
    shift = np.where(quad, (4 - k) % 4, 0)
    cols = (np.arange(4)[None, :] + shift[:, None]) % 4
    corners = np.take_along_axis(corners, cols, 1)
    he_src = np.take_along_axis(he_src, cols, 1)
    child_topo = build_topology(np.full(len(h), 4), corners.ravel(), mask.shape[0])

    src = he_src.ravel()
    has_src = src >= 0
    h_sharp = np.where(has_src, decay(level.edge_sharpness[np.maximum(src, 0)]), 0.0)
    h_bound = has_src & level.true_boundary[np.maximum(src, 0)]
    n_child_edges = len(child_topo.edges)
    edge_sharp = np.zeros(n_child_edges)
    np.maximum.at(edge_sharp, child_topo.edge, h_sharp)
    true_boundary = np.zeros(n_child_edges, dtype=bool)
    true_boundary[child_topo.edge[h_bound]] = True
    return Refinement(
        mask=mask,
        topo=child_topo,
        edge_sharpness=edge_sharp,
        vertex_sharpness=np.concatenate([np.zeros(nf + ne),
                                         decay(level.vertex_sharpness[verts])]),
        true_boundary=true_boundary,
        valid=complete & ~bad_support,
        target=target[f] & ~level.hole[f],
        face=f,
        corner=k,
        quad=quad,
    )


def subdivide(level: Level, keep: Mask | None, target: Mask | None,
              plan: Refinement | None = None) -> Level:
    """Refine the faces ``keep`` of ``level`` once; their children form the next level.

    keep: (F,) faces to subdivide (the irregular ones and the rings around them that
    their children's patches need); target: (F,) faces whose children are still to
    be covered by patches; plan: their :func:`refinement`, when already known (a
    level identical in structure to one refined before). Returns the child
    :class:`Level`.
    """
    if plan is None:
        if keep is None or target is None:
            raise ValueError("subdivide needs keep and target, or their plan")
        plan = refinement(level, keep, target)
    f, k, quad = plan.face, plan.corner, plan.quad
    size = 0.5 ** (level.depth[f] + 1)
    ptex_base = level.ptex[f]
    return Level(
        topo=plan.topo,
        edge_sharpness=plan.edge_sharpness,
        vertex_sharpness=plan.vertex_sharpness,
        stencil=(plan.mask @ level.stencil).tocsr(),
        valid=plan.valid,
        true_boundary=plan.true_boundary,
        ptex=np.where(quad, ptex_base, ptex_base + k),
        depth=np.where(quad, level.depth[f] + 1, 0),
        origin=np.where(quad[:, None],
                        level.origin[f] + _CORNER_OFFSETS[k % 4] * size[:, None], 0.0),
        hole=level.hole[f],
        target=plan.target,
    )


def same_structure(a: Level, b: Level) -> bool:
    """Whether levels ``a`` and ``b`` refine alike: equal topology, sharpness, validity,
    boundaries, holes and targets (deep levels around isolated features repeat)."""
    pairs = ((a.topo.counts, b.topo.counts), (a.topo.vert, b.topo.vert),
             (a.edge_sharpness, b.edge_sharpness), (a.vertex_sharpness, b.vertex_sharpness),
             (a.valid, b.valid), (a.true_boundary, b.true_boundary), (a.hole, b.hole),
             (a.target, b.target))
    return all(x.shape == y.shape and np.array_equal(x, y) for x, y in pairs)


def base_level(topo: Topology, n_points: int, edge_sharpness: NDArray[np.float64],
               vertex_sharpness: NDArray[np.float64], hole: Mask, ptex: NDArray[np.int64],
               smooth_triangles: bool) -> Level:
    """The unrefined mesh as level 0 (every point exact, every face a target)."""
    true_boundary = topo.edge_faces == 1
    return Level(
        topo=topo,
        edge_sharpness=np.where(true_boundary, SHARPNESS_INFINITE, edge_sharpness),
        vertex_sharpness=vertex_sharpness,
        stencil=sp.identity(n_points, format="csr"),
        valid=np.ones(n_points, dtype=bool),
        true_boundary=true_boundary,
        ptex=ptex,
        depth=np.zeros(topo.n_faces, dtype=np.int64),
        origin=np.zeros((topo.n_faces, 2)),
        hole=hole,
        target=~hole,
        smooth_triangles=smooth_triangles,
    )
