"""Export a shot for the viewer: the ground's patch table and control vertices per frame,
its polygon stand-in, the ball and character prims with their world matrices, and the
contact gaps between them and the ground's limit surface.
"""

import os

import numpy as np
from pxr import Usd

from palooza.apps.viewer.package import ScenePackage
from palooza.apps.viewer.stitching import edge_tables
from palooza.errors import PaloozaError
from palooza.polymesh import edge_table, fan_triangles, half_edges
from palooza.shot.gaps import contact_targets, limit_gaps
from palooza.subdiv.basis import patch_weights
from palooza.subdiv.bounds import (
    bounding_spheres,
    curvature_bounds,
    normal_cones,
    patch_controls,
)
from palooza.subdiv.mesh import Mesh
from palooza.subdiv.patches import PatchTable
from palooza.usd import gprims
from palooza.usd.camera import camera_views, shot_cameras
from palooza.usd.ground import Ground
from palooza.usd.mesh import find_mesh, polygons, subdiv_mesh, world_points
from palooza.usd.stage import open_stage, stage_info, transform_times, world_matrices

MIN_LEVEL, MAX_LEVEL = 2, 10
TOLERANCE = 8e-5  # of the ground's bounding-box diagonal
BALL_COLOR, CHARACTER_COLOR = [0.85, 0.75, 0.35], [0.55, 0.55, 0.62]  # without displayColor
GPRIMS = {
    "Mesh": "mesh",
    "Sphere": "sphere",
    "Cube": "cube",
    "Capsule": "capsule",
    "Cylinder": "cylinder",
    "Cone": "cone",
}


def shot_frames(stage: Usd.Stage, prims: list[Usd.Prim]) -> np.ndarray:
    """Whole frames of the stage's time range (startTimeCode to endTimeCode) where it
    authors one, else those spanned by the prims' transform samples, else frame 0."""
    if stage.HasAuthoredTimeCodeRange():
        start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
        return np.arange(np.floor(start), np.ceil(end) + 1)
    times = sorted({t for p in prims for t in transform_times(p)})
    if times:
        return np.arange(np.floor(times[0]), np.ceil(times[-1]) + 1)
    return np.array([0.0])


def drawing_table(mesh: Mesh, tolerance: float = TOLERANCE) -> PatchTable:
    """The shallowest patch table whose B-spline end caps are within ``tolerance`` of the
    diagonal from the exact limit surface (checked on 4 x 4 samples of the deepest patches).

    Regular faces are exact at any level; only patches at extraordinary vertices
    approximate, and their error (largest on their edges, so also the gap to their
    neighbours) shrinks by about 1.7 per isolation level.
    """
    diagonal = np.linalg.norm(np.ptp(mesh.points, axis=0))
    g = np.linspace(0.0, 1.0, 5)
    s, t = (a.reshape(-1) for a in np.meshgrid(g, g))
    for level in range(MIN_LEVEL, MAX_LEVEL + 1):
        table = mesh.patch_table(level)
        deep = np.flatnonzero(table.size < 1.0)
        if not len(deep):
            return table
        cv = table.control_vertices(mesh.points)[table.cvs[deep]]
        drawn = np.einsum("sk,pkc->psc", patch_weights(s, t)[0], cv).reshape(-1, 3)
        u = (table.origin[deep, None, 0] + table.size[deep, None] * s).reshape(-1)
        v = (table.origin[deep, None, 1] + table.size[deep, None] * t).reshape(-1)
        exact = mesh.evaluate(np.repeat(table.face[deep], len(s)), u, v)[0]
        if np.linalg.norm(drawn - exact, axis=1).max() <= tolerance * diagonal:
            break
    return table




def _export_ground(pkg, prim, frames):
    shape = polygons(prim, float(frames[0]))
    counts, indices = shape.counts, shape.indices
    points, animated = world_points(prim, frames)
    table = drawing_table(subdiv_mesh(prim, float(frames[0])))
    if len(table) == 0:
        raise PaloozaError(f"{prim.GetPath()} has no limit surface to draw")
    sign = -1.0 if shape.left_handed else 1.0
    double_sided = bool(gprims.attributes(prim, ("doubleSided",), frames[0])["doubleSided"])
    cv = np.stack([table.control_vertices(p) for p in points])
    ctrl = [patch_controls(table.cvs, c) for c in cv]
    cones = np.stack([normal_cones(c, sign) for c in ctrl])
    if double_sided:
        cones[..., 3] = np.pi  # both sides are drawn: no patch is back-facing
    edge_key, edge_shift, key_count = edge_tables(table, counts, indices)
    pkg.add("ground.cvIndex", table.cvs)
    pkg.add("ground.cvFrames", cv)
    pkg.add("ground.bounds", np.stack([bounding_spheres(c) for c in ctrl]))
    pkg.add("ground.cones", cones)
    pkg.add("ground.curvature", np.stack([curvature_bounds(c) for c in ctrl]))
    pkg.add("ground.edgeKey", edge_key)
    pkg.add("ground.edgeShift", edge_shift)
    pkg.add("standin.points", points)
    edges = edge_table(half_edges(counts, indices), len(shape.points))[0]
    pkg.add("standin.edges", edges.reshape(-1))
    pkg.add("standin.triangles", fan_triangles(counts, indices).reshape(-1))
    pkg.meta["ground"] = {
        "path": str(prim.GetPath()),
        "patchCount": len(table),
        "cvCount": cv.shape[1],
        "keyCount": key_count,
        "normalSign": sign,
        "doubleSided": double_sided,
        "animated": bool(animated),
    }
    return np.concatenate([points.min(axis=(0, 1)), points.max(axis=(0, 1))])


def _export_shape(pkg, prim, frames, key, default_color):
    kind = GPRIMS[prim.GetTypeName()]
    color, opacity = gprims.display(prim, default_color)
    spec = {
        "path": str(prim.GetPath()),
        "kind": kind,
        "color": color,
        "opacity": opacity,
        "matrices": pkg.add(
            f"{key}.matrices", world_matrices(prim, frames).reshape(len(frames), 16)
        ),
    }
    attrs = gprims.attributes(prim, ("radius", "height", "size", "axis"), frames[0])
    if kind == "mesh":
        shape = polygons(prim, float(frames[0]))
        spec["points"] = pkg.add(f"{key}.points", shape.points)
        tris = fan_triangles(shape.counts, shape.indices)
        if shape.left_handed:
            tris = tris[:, ::-1]
        spec["triangles"] = pkg.add(f"{key}.triangles", tris.reshape(-1))
    spec.update(
        {k: (str(v) if k == "axis" else float(v)) for k, v in attrs.items() if v is not None}
    )
    return spec


def _export_cameras(pkg, stage, frames):
    """The shot's perspective cameras with their animation (others are left out)."""
    specs = []
    for path in shot_cameras(stage):
        try:
            matrices, tan_half, aspect = camera_views(stage, path, frames)
        except PaloozaError:
            continue
        k = len(specs)
        specs.append({
            "path": path,
            "matrices": pkg.add(f"camera.{k}.matrices", matrices.reshape(len(frames), 16)),
            "fov": pkg.add(f"camera.{k}.fov", np.degrees(2 * np.arctan(tan_half / aspect))),
            "aspect": float(aspect[0]),
        })
    return specs


def export_scene(shot: str | os.PathLike, ground: str, ball: str | None = None,
                 character: str | None = None,
                 contacts: list[str] | None = None) -> ScenePackage:
    """Everything the viewer draws for SHOT, as a :class:`ScenePackage`.

    ground: path of the UsdGeom.Mesh drawn as its Catmull-Clark limit surface.
    ball, character: prim paths drawn with their animation (skipped when absent from
    the stage); contacts: prim paths whose lowest point should touch the ground,
    default: the character's prims named like feet.
    """
    stage = open_stage(shot)
    ground_prim = find_mesh(stage, ground)
    roles = [(ball, BALL_COLOR), (character, CHARACTER_COLOR)]
    actors = [(stage.GetPrimAtPath(p), color) for p, color in roles if p]
    actors = [(p, color) for p, color in actors if p and p.IsValid()]
    ball_prim = stage.GetPrimAtPath(ball) if ball else None
    frames = shot_frames(stage, [p for p, _ in actors])
    info = stage_info(stage)
    pkg = ScenePackage(
        {
            "name": str(shot),
            "upAxis": info.up_axis,
            "frames": frames.tolist(),
            "timeCodesPerSecond": info.time_codes_per_second,
        }
    )
    box = _export_ground(pkg, ground_prim, frames)
    shapes: list[dict[str, object]] = []
    for actor, color in actors:
        for prim in gprims.visible_gprims(actor, GPRIMS):
            shapes.append(_export_shape(pkg, prim, frames, f"shape.{len(shapes)}", color))
    pkg.meta["shapes"] = shapes
    limit = Ground(stage, ground)
    character_prim = stage.GetPrimAtPath(character) if character else None
    targets = contact_targets(stage, frames, ball_prim, character_prim, contacts, info.up)
    contact_specs = []
    for k, contact in enumerate(targets):
        point, surface, gap = limit_gaps(limit, frames, contact, info.up)
        contact_specs.append(
            {
                "name": contact.name,
                "point": pkg.add(f"contact.{k}.point", point),
                "surface": pkg.add(f"contact.{k}.surface", surface),
                "gap": pkg.add(f"contact.{k}.gap", gap),
            }
        )
    pkg.meta["contacts"] = contact_specs
    pkg.meta["cameras"] = _export_cameras(pkg, stage, frames)
    pkg.meta["bounds"] = {"min": box[:3].tolist(), "max": box[3:].tolist()}
    return pkg
