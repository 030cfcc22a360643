"""Limit-surface queries on a 10k-face ground: 100k closest points against the 1 s target.

Prints the best of several runs (wall clock and this process's CPU time, since the
machine is shared) for building the query structure (patch polynomials, hulls, BVH)
and for closest-point and ray queries, side by side with the approximate alternative
(nearest sample of a dense tessellation, scipy's cKDTree) and its error; then the
accuracy of the exact queries.
"""

import time

import numpy as np
from scipy.spatial import cKDTree

from palooza.subdiv.mesh import Mesh
from palooza.subdiv.queries import LimitSurface

N = 100_000


def ground(n=100, seed=0):
    """An n x n quad ground (10k faces) with hills and per-vertex noise."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    z = 0.8 * np.sin(0.3 * x) * np.cos(0.2 * y) + 0.1 * rng.normal(size=x.shape)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    v0 = (j * (n + 1) + i).ravel()
    quads = np.stack((v0, v0 + 1, v0 + n + 2, v0 + n + 1), axis=1)
    return Mesh(np.stack((x.ravel(), y.ravel(), z.ravel()), 1), np.full(len(quads), 4),
                quads.ravel())


def best(fn, repeat=5):
    """(result, best wall seconds, best CPU seconds) over ``repeat`` runs."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return out, min(wall), min(cpu)


def main():
    mesh = ground()
    table = mesh.patch_table()
    cv = table.control_vertices(mesh.points)
    rng = np.random.default_rng(1)
    xy = rng.uniform(1.0, 99.0, size=(N, 2))
    surface_z = mesh.limit_surface.raycast(np.c_[xy, np.full(N, 10.0)],
                                           np.tile([0.0, 0.0, -1.0], (N, 1))).point[:, 2]
    near = np.c_[xy, surface_z + rng.uniform(-0.25, 0.25, N)]
    band = np.c_[xy, surface_z + rng.uniform(-1.0, 1.5, N)]
    origins = np.c_[xy, np.full(N, 5.0)]
    directions = np.c_[rng.uniform(-0.3, 0.3, (N, 2)), -np.ones(N)]

    rows = []
    surf, wall, cpu = best(lambda: LimitSurface(table, cv))
    rows.append((f"build: {len(table)} patches (polynomials, hulls, BVH)", wall, cpu, ""))
    hit_near, wall, cpu = best(lambda: surf.closest_point(near))
    rows.append(("closest_point, 100k within 0.25 of the ground", wall, cpu, "<= 1 s"))
    hit_band, wall, cpu = best(lambda: surf.closest_point(band))
    rows.append(("closest_point, 100k from -1 to +1.5 above", wall, cpu, "<= 1 s"))
    rays, wall, cpu = best(lambda: surf.raycast(origins, directions))
    rows.append(("raycast, 100k slanted rays down", wall, cpu, ""))
    verts = mesh.tessellate(3)[0]
    tree, wall, cpu = best(lambda: cKDTree(verts), 3)
    rows.append((f"approx: cKDTree over {len(verts)} tessellation samples", wall, cpu, ""))
    (dense_d, _), wall, cpu = best(lambda: tree.query(near), 3)
    rows.append(("approx: its 100k nearest-sample queries", wall, cpu, ""))
    print(f"{'case':52s} {'wall s':>9s} {'cpu s':>9s}  target")
    for name, w, c, target in rows:
        print(f"{name:52s} {w:9.4f} {c:9.4f}  {target}")

    diag = surf.diagonal
    print(f"\naccuracy (bounding-box diagonal {diag:.4g}; target 1e-7 of it):")
    for name, x, hit in (("near", near, hit_near), ("band", band, hit_band)):
        P, du, dv = mesh.evaluate(hit.face, hit.u, hit.v)
        r = x - hit.point
        inner = (hit.u > 1e-9) & (hit.u < 1 - 1e-9) & (hit.v > 1e-9) & (hit.v < 1 - 1e-9)
        tangential = np.maximum(np.abs(np.einsum("ij,ij->i", r, du)) / np.linalg.norm(du, axis=1),
                                np.abs(np.einsum("ij,ij->i", r, dv)) / np.linalg.norm(dv, axis=1))
        print(f"  closest ({name}): |point - evaluate(face, u, v)| max "
              f"{np.abs(P - hit.point).max() / diag:.1e}, tangential residual max "
              f"{tangential[inner].max() / diag:.1e} (x diagonal)")
    print(f"  approx nearest sample: distance error mean "
          f"{np.mean(dense_d - hit_near.distance):.2e}, max "
          f"{np.max(dense_d - hit_near.distance):.2e} (stage units); never below exact: "
          f"{bool(np.all(dense_d >= hit_near.distance - 1e-12))}")
    unit = directions / np.linalg.norm(directions, axis=1)[:, None]
    on_ray = np.linalg.norm(origins + rays.distance[:, None] * unit - rays.point, axis=1)
    found = rays.face >= 0
    off = np.abs(mesh.evaluate(rays.face[found], rays.u[found], rays.v[found])[0]
                 - rays.point[found]).max()
    print(f"  raycast: misses {int(np.sum(~found))}, off-ray max "
          f"{on_ray[found].max() / diag:.1e}, |point - evaluate| max {off / diag:.1e}")


if __name__ == "__main__":
    main()
