"""Agreement of palooza's limit surface with OpenSubdiv's on a mesh, location by location.

Locations: a 7 x 7 (u, v) grid on every ptex face with surface, corners included and
points 1e-4 from the edges (inside the deepest end caps at extraordinary vertices).
"""

import numpy as np

from palooza.subdiv.mesh import Mesh
from tests.reference import osd

GRID = np.array([0.0, 1e-4, 0.25, 0.5, 0.75, 1 - 1e-4, 1.0])


def locations(mesh):
    """(face, u, v) of the sample grid on every ptex face that has a surface."""
    uu, vv = np.meshgrid(GRID, GRID)
    n = uu.size
    faces = np.flatnonzero(~mesh.ptex_hole)
    return np.repeat(faces, n), np.tile(uu.ravel(), len(faces)), np.tile(vv.ravel(), len(faces))


def agreement(kwargs):
    """Max position error / bbox diagonal and max relative derivative error.

    OpenSubdiv's derivatives on the ptex sub-faces of non-quads are twice the
    derivatives with respect to the sub-face's (u, v) (its patches are parameterised
    over half the parent); palooza returns the true d/du, d/dv, so those reference
    derivatives are halved before comparing.
    """
    mesh = Mesh(**kwargs)
    face, u, v = locations(mesh)
    p, du, dv = mesh.evaluate(face, u, v)
    rp, rdu, rdv = osd.evaluate(kwargs, face, u, v)
    sub_face = np.repeat(mesh.topology.counts != 4, mesh.ptex_count)[face]
    scale = np.where(sub_face, 0.5, 1.0)[:, None]
    diag = np.linalg.norm(np.ptp(mesh.points, axis=0))
    pos = np.linalg.norm(p - rp, axis=1).max() / diag
    rel = [np.linalg.norm(d - r * scale, axis=1) / np.linalg.norm(r * scale, axis=1)
           for d, r in ((du, rdu), (dv, rdv))]
    return pos, float(np.max(rel)), len(face)
