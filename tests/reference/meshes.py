"""Test meshes as ``Mesh`` keyword arguments: every feature OpenSubdiv must agree on.

Cube (valence 3), torus, terrain grid, capsules with valence 3/5/6/8 vertices,
triangles and pentagons, an L-shaped grid (boundary vertex with 3 faces), creases,
corners and holes.
"""

import numpy as np


def grid(nx, ny, height=None):
    """(nx x ny)-quad grid over [0, nx] x [0, ny] with z = height(x, y)."""
    x, y = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0))
    z = np.zeros_like(x) if height is None else height(x, y)
    points = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    v0 = (j * (nx + 1) + i).ravel()
    quads = np.stack([v0, v0 + 1, v0 + nx + 2, v0 + nx + 1], 1)
    return dict(points=points, face_vertex_counts=np.full(len(quads), 4),
                face_vertex_indices=quads.ravel())


def terrain(nx=8, ny=8):
    """A height-field ground with gentle hills."""
    return grid(nx, ny, lambda x, y: 0.6 * np.sin(0.7 * x) * np.cos(0.5 * y) + 0.05 * x * y / nx)


def cube():
    points = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    return dict(points=points, face_vertex_counts=np.full(6, 4),
                face_vertex_indices=np.ravel(faces))


def torus(nu=8, nv=6, r_major=2.0, r_minor=0.7):
    a, b = np.meshgrid(np.arange(nu) * 2 * np.pi / nu, np.arange(nv) * 2 * np.pi / nv)
    points = np.stack([(r_major + r_minor * np.cos(b)) * np.cos(a),
                       (r_major + r_minor * np.cos(b)) * np.sin(a),
                       r_minor * np.sin(b) + 0.1 * np.cos(3 * a)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv))
    idx = lambda ii, jj: (jj % nv) * nu + ii % nu  # noqa: E731
    quads = np.stack([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)], -1)
    return dict(points=points, face_vertex_counts=np.full(nu * nv, 4),
                face_vertex_indices=quads.reshape(-1))


def capsule(n, offset=(0.0, 0.0, 0.0)):
    """Closed tube of 2n columns with fan caps: cap centres of valence n, every other
    cap-ring vertex of valence 3."""
    cols = 2 * n
    ang = np.arange(cols) * 2 * np.pi / cols
    rings = [np.stack([np.cos(ang), np.sin(ang) * 1.2, np.full(cols, z)], 1) for z in (0, .6, 1.2)]
    points = np.concatenate(rings + [[[0, 0, -0.5]], [[0, 0, 1.7]]]) + np.asarray(offset)
    bottom, top = 3 * cols, 3 * cols + 1
    faces = []
    for r in range(2):
        for c in range(cols):
            a, b = r * cols + c, r * cols + (c + 1) % cols
            faces.append([a, b, b + cols, a + cols])
    for c in range(0, cols, 2):
        faces.append([bottom, (c + 2) % cols, c + 1, c])
        t = 2 * cols
        faces.append([top, t + c, t + c + 1, t + (c + 2) % cols])
    return points, faces


def valences():
    """Three capsules (valence 5, 6, 8 cap centres, valence 3 ring vertices)."""
    points, faces = [], []
    for k, n in enumerate((5, 6, 8)):
        p, f = capsule(n, offset=(3.0 * k, 0.0, 0.0))
        base = sum(len(q) for q in points)
        points.append(p)
        faces += [[base + i for i in face] for face in f]
    return dict(points=np.concatenate(points), face_vertex_counts=np.full(len(faces), 4),
                face_vertex_indices=np.ravel(faces))


def polygons():
    """A closed pentagonal prism (pentagons and quads) next to a tetrahedron (triangles)
    and an open fan of triangles and quads."""
    ang = np.arange(5) * 2 * np.pi / 5
    ring = np.stack([np.cos(ang), np.sin(ang), np.zeros(5)], 1)
    prism = np.concatenate([ring, ring + [0, 0, 1.3]])
    faces = [[4, 3, 2, 1, 0], [5, 6, 7, 8, 9]] + [[i, (i + 1) % 5, 5 + (i + 1) % 5, 5 + i]
                                                  for i in range(5)]
    tet = np.array([[3, 0, 0], [4, 0, 0], [3.4, 1, 0], [3.4, 0.4, 0.9]])
    faces += [[10, 12, 11], [10, 11, 13], [11, 12, 13], [12, 10, 13]]
    fan = np.array([[6, 0, 0], [7, 0, 0.2], [7, 1, 0], [6, 1, 0.3], [5.2, 0.5, 0], [6.5, -0.8, 0]])
    faces += [[14, 15, 16, 17], [14, 17, 18], [14, 19, 15]]
    points = np.concatenate([prism, tet, fan])
    return dict(points=points, face_vertex_counts=[len(f) for f in faces],
                face_vertex_indices=np.concatenate(faces))


def l_shape():
    """An L-shaped grid: its inner corner is a boundary vertex with three faces."""
    g = grid(4, 4, lambda x, y: 0.2 * np.sin(x) * np.cos(y))
    quads = g["face_vertex_indices"].reshape(-1, 4)
    keep = ~((quads[:, 0] % 5 >= 2) & (quads[:, 0] // 5 >= 2))
    return dict(g, face_vertex_counts=np.full(keep.sum(), 4),
                face_vertex_indices=quads[keep].ravel())


def creased(sharpness):
    """Terrain with a crease chain across it and one crease edge off it."""
    g = terrain(6, 6)
    chain = 3 * 7 + np.arange(7)
    return dict(g, crease_indices=np.concatenate([chain, [9, 10]]), crease_lengths=[7, 2],
                crease_sharpnesses=[sharpness, sharpness])


def cornered():
    """Terrain with an inf-sharp and a semi-sharp interior corner, and a sharp cube loop."""
    return dict(terrain(6, 6), corner_indices=[16, 32], corner_sharpnesses=[10.0, 1.5])


def holed():
    """Terrain with two hole faces (one interior, one on the boundary)."""
    return dict(terrain(6, 6), hole_indices=[14, 5])


def cube_features():
    """Cube with a semi-sharp crease loop (varying per edge), a corner and a hole."""
    return dict(cube(), crease_indices=[0, 1, 3, 2, 0], crease_lengths=[5],
                crease_sharpnesses=[2.7, 0.5, 1.0, 10.0], corner_indices=[7],
                corner_sharpnesses=[3.0], hole_indices=[1])


def mixed_terrain(n=8):
    """Terrain with a 2 x 2 block of quads split into triangles: quads that touch a
    triangle only at a corner have valence-4 vertices yet are not regular patches."""
    mesh = terrain(n, n)
    quads = mesh["face_vertex_indices"].reshape(-1, 4)
    rows, cols = np.divmod(np.arange(len(quads)), n)
    split = (rows >= 3) & (rows <= 4) & (cols >= 3) & (cols <= 4)
    faces = [f for q, cut in zip(quads.tolist(), split, strict=True)
             for f in ([q[:3], [q[0], q[2], q[3]]] if cut else [q])]
    return dict(points=mesh["points"], face_vertex_counts=[len(f) for f in faces],
                face_vertex_indices=[v for f in faces for v in f])


def cases():
    """Name -> Mesh keyword arguments of every OpenSubdiv agreement case."""
    out = {
        "cube": cube(),
        "torus": torus(),
        "terrain": terrain(),
        "valence 3/5/6/8": valences(),
        "triangles+pentagons": polygons(),
        "quads meeting triangles": mixed_terrain(),
        "smooth triangles": dict(polygons(), triangle_subdivision_rule="smooth"),
        "L boundary": l_shape(),
        "boundary none": dict(terrain(6, 5), interpolate_boundary="none"),
        "boundary edgeOnly": dict(l_shape(), interpolate_boundary="edgeOnly"),
        "boundary edgeAndCorner": dict(terrain(5, 4), interpolate_boundary="edgeAndCorner"),
        "corners": cornered(),
        "holes": holed(),
        "cube creases/corner/hole": cube_features(),
    }
    for s in (0.5, 1.0, 2.7, 10.0):
        out[f"crease {s}"] = creased(s)
    return out
