"""Limit-surface evaluator throughput and build time, side by side with OpenSubdiv.

A ~10k-quad ground with extraordinary vertices (a 50 x 50 grid with some quads cut into
triangles, subdivided once), 8 x 8 locations per ptex face. OpenSubdiv:
Far::LimitStencilTableFactory::Create (build) and LimitStencilTable::UpdateValues +
UpdateDerivs (per frame), timed inside tests/reference/osd_eval.cpp (-O2), in float
(OpenSubdiv's default ``Far::LimitStencilTable``) and in double
(``LimitStencilTableReal<double>``): each of palooza's precisions is compared with the
same precision. palooza:
Mesh(...) + mesh.evaluator(...) (build) and ev(points, out=buffer) (per frame, into
a buffer reused frame after frame, as OpenSubdiv writes into its own). Two floors for
the bytes ev writes (P, dPdu, dPdv): numpy filling an array of that size again and
again (it stays in the last-level cache when it fits), and those bytes at the write
bandwidth to memory (a 1 GiB fill). Best of three
interleaved rounds (OpenSubdiv, then palooza): the machine is shared and its load
drifts. One BLAS thread (OPENBLAS_NUM_THREADS=1) unless set otherwise; ev runs with
one thread (as OpenSubdiv's reference) and with two (``threads=2``: two Python
threads share the GEMMs), reported separately.
"""

import os
import sys
from pathlib import Path

# one BLAS thread, like the single-threaded OpenSubdiv reference (and the shared
# 2-core machine thrashes with more)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from timing import best  # noqa: E402

from palooza.subdiv.mesh import Mesh  # noqa: E402
from palooza.subdiv.refine import base_level, subdivide  # noqa: E402
from tests.reference import osd  # noqa: E402


def ground(n=50, split_every=25, seed=0):
    """Mesh keyword arguments of the benchmark ground."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    z = 0.8 * np.sin(0.3 * x) * np.cos(0.2 * y) + rng.normal(0, 0.05, x.shape)
    points = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    v0 = (j * (n + 1) + i).ravel()
    quads = np.stack([v0, v0 + 1, v0 + n + 2, v0 + n + 1], 1)
    cut = rng.random(len(quads)) < 1.0 / split_every
    tris = np.concatenate([quads[cut][:, [0, 1, 2]], quads[cut][:, [0, 2, 3]]])
    coarse = Mesh(points, np.r_[np.full((~cut).sum(), 4), np.full(len(tris), 3)],
                  np.r_[quads[~cut].ravel(), tris.ravel()])
    base = base_level(coarse.topology, len(points), coarse.edge_sharpness,
                      coarse.vertex_sharpness, coarse.hole, coarse.ptex_start, False)
    every = np.ones(coarse.topology.n_faces, dtype=bool)
    fine = subdivide(base, every, every)
    return dict(points=fine.stencil @ points, face_vertex_counts=fine.topo.counts,
                face_vertex_indices=fine.topo.vert)


def _write_bandwidth(nbytes=2**30):
    """Bytes per second numpy writes into an array far larger than any cache."""
    big = np.empty(nbytes // 8)
    return big.nbytes / best(lambda: big.fill(1.0), 3)


def main():
    kw = ground()
    mesh = Mesh(**kw)
    nf = mesh.n_ptex_faces
    g = (np.arange(8) + 0.5) / 8
    uu, vv = np.meshgrid(g, g)
    face = np.repeat(np.arange(nf), 64)
    u, v = np.tile(uu.ravel(), nf), np.tile(vv.ravel(), nf)
    n = len(face)
    valence = mesh.topology.vertex_faces()
    print(f"mesh: {nf} quads, {int(((valence != 4) & (valence > 2)).sum())} interior "
          f"extraordinary vertices; {n} locations (8x8 per face)\n")

    why = osd.available()
    build, ev_time, floor, nbytes, ref = {}, {}, {}, {}, {}
    for _ in range(3):  # rounds interleave both sides: the machine's load drifts
        if why is None:
            this = osd.bench(kw, face, u, v, repeats=3)
            ref = {k: min(ref.get(k, np.inf), t) for k, t in this.items()}
        for dtype in (np.float64, np.float32):
            name = np.dtype(dtype).name
            build[name] = min(build.get(name, np.inf),
                              best(lambda dtype=dtype: Mesh(**kw).evaluator(face, u, v,
                                                                           dtype=dtype), 1))
            points = kw["points"].astype(dtype)
            for threads in (1, 2):
                ev = mesh.evaluator(face, u, v, dtype=dtype, threads=threads)
                buffer = ev.empty()
                ev(points, out=buffer)
                t = best(lambda ev=ev, points=points, buffer=buffer: ev(points, out=buffer), 10)
                ev_time[name, threads] = min(ev_time.get((name, threads), np.inf), t)
            out = np.empty((9, n), dtype=dtype)
            floor[name] = min(floor.get(name, np.inf), best(lambda out=out: out.fill(1.0), 10))
            nbytes[name] = out.nbytes
    # write bandwidth past every cache: a fill of the same bytes as ev's output stays in
    # the last-level cache when the output fits (the float32 one does, on this machine)
    bandwidth = _write_bandwidth()
    print(f"memory write bandwidth (1 GiB fill): {bandwidth / 1e9:.1f} GB/s\n")
    # each precision against OpenSubdiv's table of the same precision
    osd_name = {"float64": "double", "float32": "float"}

    def compare(label, ours, theirs, scale=1.0):
        other = f"{scale * theirs:12.3f}" if ref else f"{'n/a':>12s}"
        ratio = f"{theirs / ours:7.1f}x" if ref else ""
        print(f"  {label:36s} {scale * ours:12.3f} {other} {ratio}")

    for name in ("float64", "float32"):
        theirs = osd_name[name]
        print(f"{name}, against LimitStencilTableReal<{theirs}>:")
        print(f"  {'':36s} {'palooza':>12s} {'OpenSubdiv':>12s} {'ratio':>8s}")
        compare("build (s)", build[name], ref.get(f"{theirs}_build", np.nan))
        for threads in (1, 2):
            t_ev = ev_time[name, threads]
            compare(f"ev(points), {threads} thread{'s' * (threads > 1)} (ms)", t_ev,
                    ref.get(f"{theirs}_update", np.nan), 1e3)
            print(f"  {'  locations / s (millions)':36s} {n / t_ev / 1e6:12.1f} "
                  + (f"{n / ref[f'{theirs}_update'] / 1e6:12.1f}" if ref else ""))
            print(f"  {'  floor: fill ' + f'{nbytes[name] / 2**20:.0f} MiB (ms)':36s} "
                  f"{1e3 * floor[name]:12.3f}   ev / floor = {t_ev / floor[name]:.2f}")
            dram = nbytes[name] / bandwidth
            print(f"  {'  floor: the same bytes to DRAM (ms)':36s} {1e3 * dram:12.3f}   "
                  f"ev / floor = {t_ev / dram:.2f}")
    if ref:
        print(f"\nOpenSubdiv limit stencils: {int(ref['float_stencils'])} stencils, "
              f"{int(ref['float_weights'])} weights")
    else:
        print(f"\nOpenSubdiv: n/a ({why})")


if __name__ == "__main__":
    main()
