"""Pictures of a shot as the tools see it, in software: the ground's limit surface, the
ball with markings that show its rotation, the character, and the contact gaps coloured.

The stage form of ``palooza render``: it reads an open stage and returns images as
arrays (no file I/O, no GPU, no browser); the front-end lays them out as a contact
sheet. The ground is drawn as its Catmull-Clark limit surface (the ptex faces' grids,
:meth:`palooza.subdiv.mesh.Mesh.tessellate`), not the polygon stand-in.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pxr import Usd

from palooza.geometry import raster, shapes
from palooza.polymesh import fan_triangles
from palooza.shot.gaps import contact_targets, limit_gaps
from palooza.usd import gprims
from palooza.usd.camera import camera_views, shot_cameras
from palooza.usd.ground import Ground
from palooza.usd.mesh import polygons
from palooza.usd.stage import stage_info, world_matrices

GROUND_COLOR = (0.45, 0.55, 0.35)
BALL_COLOR, CHARACTER_COLOR = (0.85, 0.75, 0.35), (0.55, 0.55, 0.62)
MARKING_COLOR = (0.8, 0.12, 0.1)
GORES = 6  # coloured segments round the ball, alternately marked and clear
GROUND_TRIANGLES = 120_000  # the limit surface's tessellation aims at about this many
GAP_FULL_SCALE_M = 0.05  # a gap this large (in meters) is drawn fully red
FIELD_OF_VIEW = np.radians(45.0)  # horizontal, of the framing camera
SKY_TOP, SKY_BOTTOM = np.array([0.55, 0.68, 0.85]), np.array([0.9, 0.92, 0.95])


@dataclass(frozen=True)
class ShotPictures:
    """What :func:`render_stage` drew.

    frames: (F,) time codes; images: (F, height, width, 3) uint8 RGB; gaps: {contact
    name: (F,) gap to the limit surface in scene units, positive floating}; gap_scale:
    the gap drawn fully red; camera: the camera's prim path, or None for the framing
    camera.
    """

    frames: np.ndarray
    images: np.ndarray
    gaps: dict
    gap_scale: float
    camera: str | None


def gap_colors(gap: ArrayLike, scale: float) -> np.ndarray:
    """RGB in [0, 1] per gap: green touching, through yellow, to red at ``|gap| >= scale``
    (floating and sinking alike)."""
    s = np.clip(np.abs(np.asarray(gap, dtype=float)) / scale, 0.0, 1.0)[..., None]
    green, yellow, red = (np.array(c) for c in ((0.1, 0.75, 0.2), (0.95, 0.85, 0.1),
                                                (0.9, 0.1, 0.1)))
    return np.where(s < 0.5, green + (yellow - green) * 2 * s,
                    yellow + (red - yellow) * (2 * s - 1))


@dataclass
class _Part:
    """A triangle mesh in its prim's space with its world matrices and colours."""

    points: np.ndarray           # (n, 3) local, or (F, n, 3) when they deform
    triangles: np.ndarray        # (m, 3)
    matrices: np.ndarray         # (F, 4, 4) local-to-world
    colors: np.ndarray           # (m, 3), or (F, m, 3) when they change per frame
    alpha: np.ndarray | None = None  # (m,) for a see-through part (the ball)

    def world(self, i):
        m = self.matrices[i]
        points = self.points[i] if self.points.ndim == 3 else self.points
        return points @ m[:3, :3] + m[3, :3]

    def color(self, i):
        return self.colors[i] if self.colors.ndim == 3 else self.colors


def _gprim_mesh(prim, time):
    """Local triangle mesh of a drawable gprim, or None for another type."""
    kind = prim.GetTypeName()
    a = gprims.attributes(prim, ("radius", "height", "size", "axis"), time)
    axis = str(a["axis"] or "Z")
    if kind == "Mesh":
        shape = polygons(prim, float(time))
        tris = fan_triangles(shape.counts, shape.indices)
        return shape.points, tris
    if kind == "Sphere":
        return shapes.sphere(a["radius"] or 1.0)
    if kind == "Cube":
        return shapes.cube(a["size"] or 2.0)
    if kind == "Capsule":
        return shapes.capsule(a["radius"] or 0.5, a["height"] or 1.0, axis)
    if kind == "Cylinder":
        return shapes.cylinder(a["radius"] or 1.0, a["height"] or 2.0, axis)
    if kind == "Cone":
        return shapes.cone(a["radius"] or 1.0, a["height"] or 2.0, axis)
    return None


_DRAWN = ("Mesh", "Sphere", "Cube", "Capsule", "Cylinder", "Cone")


def _actor_parts(actor, frames, default, gap_of):
    """Parts of every visible gprim at and below ``actor``; ``gap_of(prim)`` gives a
    prim's (F,) contact gap colours or None."""
    parts = []
    for prim in gprims.visible_gprims(actor, _DRAWN):
        mesh = _gprim_mesh(prim, frames[0])
        if mesh is None or not len(mesh[1]):
            continue
        color = np.array(gprims.display(prim, default)[0])
        colors = np.broadcast_to(color, (len(mesh[1]), 3))
        gap_rgb = gap_of(prim)
        if gap_rgb is not None:
            colors = np.broadcast_to(gap_rgb[:, None, :], (len(frames), len(mesh[1]), 3))
        parts.append(_Part(mesh[0], mesh[1], world_matrices(prim, frames), colors))
    return parts


def _ball_part(ball, frames):
    """The ball as a marked sphere: alternate gores of its display colour, opaque, and
    clear ones, so its orientation shows from frame to frame; caps at its poles."""
    radius = float(gprims.attributes(ball, ("radius",), frames[0])["radius"] or 1.0)
    points, tris = shapes.sphere(radius, rings=18, segments=GORES * 6)
    centre = points[tris].mean(axis=1)
    longitude = np.arctan2(centre[:, 1], centre[:, 0]) % (2 * np.pi)
    marked = (np.floor(longitude * GORES / (2 * np.pi)).astype(int) % 2 == 0)
    cap = np.abs(centre[:, 2]) > 0.85 * radius
    base = np.array(gprims.display(ball, BALL_COLOR)[0])
    colors = np.where(marked[:, None], MARKING_COLOR, base)
    colors[cap] = (0.95, 0.95, 0.95)
    alpha = np.where(marked | cap, 0.85, 0.15)
    return _Part(points, tris, world_matrices(ball, frames), colors, alpha)


def _ground_level(n_faces):
    """Grid level of each ptex face so the limit surface has about GROUND_TRIANGLES."""
    return int(np.clip(np.floor(0.5 * np.log2(GROUND_TRIANGLES / (2 * max(n_faces, 1)))), 0, 4))


def _ground_part(ground, frames, up):
    """The limit surface's tessellation at the first frame, re-evaluated at the same
    (face, u, v) on every frame if the ground deforms; a checker of round-sized cells
    over the horizontal axes shows its scale and slopes."""
    mesh = ground.mesh(frames[0])
    points, tris, face, u, v = mesh.tessellate(_ground_level(int(mesh.n_ptex_faces)))
    if ground.deforming:
        points = np.stack([ground.mesh(t).evaluate(face, u, v)[0] for t in frames])
    matrices = world_matrices(ground.prim, frames)
    rest = points[0] if points.ndim == 3 else points
    centre = rest[tris].mean(axis=1) @ matrices[0][:3, :3] + matrices[0][3, :3]
    cell = _nice(np.ptp(centre, axis=0).max() / 16)
    checker = np.floor(centre[:, up == 0] / cell).sum(axis=1) % 2
    color = np.array(gprims.display(ground.prim, GROUND_COLOR)[0])
    return _Part(points, tris, matrices, color * np.where(checker[:, None] == 0, 1.0, 0.86))


def _nice(x):
    """1, 2 or 5 times a power of ten, near ``x``."""
    p = 10.0 ** np.floor(np.log10(x))
    return p * min((1, 2, 5, 10), key=lambda m: abs(m * p - x))


def _framing_camera(parts, frames, up, aspect):
    """A fixed camera, from above at three quarters, whose picture every part fills on
    every frame (the bounding box's corners fitted to 90% of the frame)."""
    points = np.concatenate([part.world(i) for part in parts for i in range(len(frames))])
    lo, hi = points.min(axis=0), points.max(axis=0)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    horizontal = np.array([0.55, 0.0, 0.85]) if up[1] else np.array([0.55, -0.85, 0.0])
    direction = np.cos(np.radians(40)) * horizontal + np.sin(np.radians(40)) * up
    tan_half = np.tan(FIELD_OF_VIEW / 2)
    target = 0.5 * (lo + hi)
    distance = 0.5 * np.linalg.norm(hi - lo) / np.sin(np.arctan(min(tan_half, tan_half / aspect)))
    for _ in range(4):
        matrix = raster.look_at(target + distance * direction, target, up)
        xy, depth = raster.project(corners, matrix, tan_half, 2.0, 2.0 / aspect)
        ndc = (xy - [1.0, 1.0 / aspect]) * [1.0, aspect]
        # Re-aim at the middle of the picture, then move in or out so it fills 90%.
        middle = 0.5 * (ndc.min(axis=0) + ndc.max(axis=0))
        d = float(np.mean(depth)) * tan_half
        target = target + d * (middle[0] * matrix[0, :3] - middle[1] * matrix[1, :3])
        distance *= np.abs(ndc - middle).max() / 0.9
    matrix = raster.look_at(target + distance * direction, target, up)
    return np.broadcast_to(matrix, (len(frames), 4, 4)), np.full(len(frames), tan_half)


def render_stage(stage: Usd.Stage, frames: ArrayLike, ground: str, ball: str | None = None,
                 character: str | None = None, camera: str | None = None,
                 contacts: list[str] | None = None, width: int = 400,
                 height: int = 300) -> ShotPictures:
    """Draw ``frames`` of the shot on ``stage``; returns :class:`ShotPictures`.

    ground: path of the UsdGeom.Mesh drawn as its limit surface; ball (a UsdGeom.Sphere,
    drawn with markings) and character (its visible gprims) are skipped when absent;
    contacts: prims whose lowest point should touch the ground, default the
    character's prims named like feet (see :mod:`palooza.shot.gaps`), drawn in their
    gap's colour. camera: a UsdGeom.Camera's path; default the shot's first camera,
    else a fixed framing camera over the ball's and character's whole motion.
    """
    frames = np.asarray(frames, dtype=float)
    info = stage_info(stage)
    surface = Ground(stage, ground)
    ball_prim = stage.GetPrimAtPath(ball) if ball else None
    ball_prim = ball_prim if ball_prim and ball_prim.IsValid() else None
    char_prim = stage.GetPrimAtPath(character) if character else None
    char_prim = char_prim if char_prim and char_prim.IsValid() else None
    scale = GAP_FULL_SCALE_M / info.meters_per_unit
    targets = contact_targets(stage, frames, ball_prim, char_prim, contacts, info.up)
    gaps, gap_rgb, discs = {}, {}, []
    for contact in targets:
        point, surface_point, gap = limit_gaps(surface, frames, contact, info.up)
        gaps[contact.name] = gap
        gap_rgb[str(contact.prim.GetPath())] = gap_colors(gap, scale)
        if contact.prim == ball_prim:
            discs.append(_disc(surface_point, contact.radius, info, gap_colors(gap, scale)))

    def gap_of(prim):
        path = str(prim.GetPath())
        for owner, rgb in gap_rgb.items():
            if path == owner or path.startswith(owner + "/"):
                return rgb
        return None

    actors = [] if char_prim is None else _actor_parts(char_prim, frames, CHARACTER_COLOR, gap_of)
    see_through = [] if ball_prim is None or not gprims.is_a(ball_prim, "Sphere") else \
        [_ball_part(ball_prim, frames)]
    if ball_prim is not None and not see_through:
        actors += _actor_parts(ball_prim, frames, BALL_COLOR, gap_of)
    opaque = [_ground_part(surface, frames, info.up), *actors, *discs]
    if camera is None:
        cameras = shot_cameras(stage)
        camera = cameras[0] if cameras else None
    if camera is not None:
        views, tan_half, _ = camera_views(stage, camera, frames)
    else:
        views, tan_half = _framing_camera(actors + see_through or opaque, frames, info.up,
                                          width / height)
    images = np.empty((len(frames), height, width, 3), dtype=np.uint8)
    for i in range(len(frames)):
        images[i] = _draw(opaque, see_through, i, views[i], tan_half[i], width, height, info.up)
    return ShotPictures(frames, images, gaps, scale, camera)


def _disc(centres, radius, info, colors):
    """A flat marker under the ball where it meets the limit surface, in its gap colour."""
    r = 0.35 * float(np.max(radius))
    points, tris = shapes.cylinder(r, 0.02 * r, info.up_axis, segments=20)
    matrices = np.broadcast_to(np.eye(4), (len(centres), 4, 4)).copy()
    matrices[:, 3, :3] = centres + 0.02 * r * info.up
    return _Part(points, tris, matrices, np.broadcast_to(colors[:, None], (len(centres),
                                                                           len(tris), 3)))


def _assemble(parts, i):
    """One triangle soup of the parts at frame index ``i``."""
    points, tris, colors, alpha, offset = [], [], [], [], 0
    for part in parts:
        world = part.world(i)
        points.append(world)
        tris.append(part.triangles + offset)
        colors.append(part.color(i))
        alpha.append(np.ones(len(part.triangles)) if part.alpha is None else part.alpha)
        offset += len(world)
    return (np.concatenate(points), np.concatenate(tris), np.concatenate(colors),
            np.concatenate(alpha))


def _shade(points, tris, colors, view, up):
    """Two-sided Lambert under a light from above and behind the camera's right."""
    light = up + 0.5 * view[0, :3] + 0.6 * view[2, :3]
    light /= np.linalg.norm(light)
    lambert = np.abs(raster.face_normals(points, tris) @ light)
    return colors * (0.35 + 0.65 * lambert)[:, None]


def _draw(opaque, see_through, i, view, tan_half, width, height, up):
    points, tris, colors, _ = _assemble(opaque, i)
    xy, depth = raster.project(points, view, tan_half, width, height)
    ids, near = raster.rasterize(xy, depth, tris, width, height)
    shaded = _shade(points, tris, colors, view, up)
    sky = SKY_TOP + (SKY_BOTTOM - SKY_TOP) * np.linspace(0, 1, height)[:, None, None]
    image = np.where(ids[..., None] >= 0, shaded[np.maximum(ids, 0)], sky)
    if see_through:
        points, tris, colors, alpha = _assemble(see_through, i)
        xy, depth = raster.project(points, view, tan_half, width, height)
        ball_ids, ball_near = raster.rasterize(xy, depth, tris, width, height)
        front = (ball_ids >= 0) & (ball_near > near)
        shaded = _shade(points, tris, colors, view, up)[ball_ids[front]]
        a = alpha[ball_ids[front]][:, None]
        image[front] = a * shaded + (1 - a) * image[front]
    return np.clip(image * 255 + 0.5, 0, 255).astype(np.uint8)
