"""Blender objects as the arrays palooza's numeric layers take.

Per-frame values come from the objects' F-curves (``FCurve.evaluate``, no frame
changes), meshes from their vertices and polygons; nothing here solves anything.
"""

import numpy as np

from palooza.errors import PaloozaError

UP = (0.0, 0.0, 1.0)  # Blender is Z up
FORWARD = (0.0, -1.0, 0.0)  # a character faces -Y in Blender's front view


def frame_range(scene):
    """The scene's frames (N,) as integers, from frame_start to frame_end."""
    return np.arange(scene.frame_start, scene.frame_end + 1)


def fcurves(obj):
    """The F-curves animating ``obj`` through its action slot (empty if none)."""
    anim = obj.animation_data
    if anim is None or anim.action is None:
        return ()
    from bpy_extras import anim_utils

    bag = anim_utils.action_get_channelbag_for_slot(anim.action, anim.action_slot)
    return bag.fcurves if bag is not None else ()


def fcurve(obj, data_path, index=0):
    return next((fc for fc in fcurves(obj) if fc.data_path == data_path
                 and fc.array_index == index), None)


def sample(obj, data_path, frames, size=3):
    """(N, size) values of ``obj.<data_path>`` on ``frames`` (N,), or (N,) for size 0:
    each component from its F-curve, or its current value where it has none."""
    current = getattr(obj, data_path)
    columns = []
    for i in range(max(size, 1)):
        fc = fcurve(obj, data_path, i)
        value = current[i] if size else current
        columns.append(np.full(len(frames), float(value)) if fc is None
                       else np.array([fc.evaluate(f) for f in frames], dtype=float))
    return np.stack(columns, axis=1) if size else columns[0]


def keys(obj, data_path, size=3):
    """What the channels ``obj.<data_path>`` are made of: per component, its keys as an
    (n, 7) array (frame and value, both handles, interpolation) with its extrapolation
    and modifier count, or ``(None, value)`` where it has no F-curve."""
    out = []
    current = getattr(obj, data_path)
    for i in range(max(size, 1)):
        fc = fcurve(obj, data_path, i)
        if fc is None:
            out.append((None, float(current[i] if size else current)))
            continue
        points = fc.keyframe_points
        table = np.empty((len(points), 7))
        for column, attr in ((slice(0, 2), "co"), (slice(2, 4), "handle_left"),
                             (slice(4, 6), "handle_right")):
            values = np.empty(2 * len(points), dtype=np.float32)
            points.foreach_get(attr, values)
            table[:, column] = values.reshape(-1, 2)
        mode = np.empty(len(points), dtype=np.int32)
        points.foreach_get("interpolation", mode)
        table[:, 6] = mode
        out.append((table, fc.extrapolation, len(fc.modifiers)))
    return out


def changed_span(old, new):
    """Frames (lo, hi) outside which channels with keys ``old`` and now ``new`` (from
    :func:`keys`) still give the same values: a key's edit changes the curve between
    its unchanged neighbours only. (inf, -inf) when nothing changed."""
    lo, hi = np.inf, -np.inf
    for a, b in zip(old, new, strict=True):
        if a[1:] != b[1:] or (a[0] is None) != (b[0] is None):
            return -np.inf, np.inf
        a, b = a[0], b[0]
        if a is None:
            continue
        if a.shape == b.shape and np.array_equal(a, b):
            continue
        m = min(len(a), len(b))
        same = np.all(a[:m] == b[:m], axis=1)
        first = int(np.argmin(same)) if not same.all() else m
        tail = np.all(a[::-1][:m] == b[::-1][:m], axis=1)
        last = len(b) - (int(np.argmin(tail)) if not tail.all() else m)
        first = min(first, last)
        lo = min(lo, b[first - 1, 0] if first > 0 else -np.inf)
        hi = max(hi, b[last, 0] if last < len(b) else np.inf)
    return lo, hi


def location(obj):
    """The object's location (3,) as float64."""
    return np.array(obj.location, dtype=float)


def mesh_arrays(obj, world=True):
    """(V (n, 3), counts (m,), indices (k,)) of a mesh object's own polygons, in world
    space by default."""
    require_mesh(obj)
    me = obj.data
    V = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", V)
    V = V.reshape(-1, 3)
    counts = np.empty(len(me.polygons), dtype=np.int64)
    me.polygons.foreach_get("loop_total", counts)
    indices = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", indices)
    if world:
        m = np.array(obj.matrix_world)
        V = V @ m[:3, :3].T + m[:3, 3]
    return V, counts, indices


def require_mesh(obj, what="mesh"):
    """Raise a PaloozaError naming what ``obj`` is unless it is a mesh object."""
    if obj is None:
        raise PaloozaError(f"no {what}: name a mesh object")
    if obj.type != 'MESH':
        kind = obj.type.lower()
        article = "an" if kind[0] in "aeiou" else "a"
        raise PaloozaError(f"'{obj.name}' is {article} {kind}, not a mesh")


def polygons(counts, indices):
    """Polygons as index lists, the face form :func:`palooza.dent.pull` takes."""
    return np.split(indices, np.cumsum(counts)[:-1])


def vertex_group_weights(obj, name):
    """(n,) weights of the vertex group ``name`` (0 where a vertex is not in it)."""
    group = obj.vertex_groups.get(name)
    if group is None:
        raise PaloozaError(f"'{obj.name}' has no vertex group '{name}'")
    weights = np.zeros(len(obj.data.vertices))
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group == group.index:
                weights[v.index] = g.weight
    if not np.any(weights > 0.0):
        raise PaloozaError(f"vertex group '{name}' of '{obj.name}' is empty (no vertex has "
                           "a weight above 0)")
    return weights


def key_per_frame(obj, data_path, frames, values, group="palooza"):
    """Replace ``obj.<data_path>`` F-curves by one linear key per frame: values (N, k)."""
    values = np.asarray(values, dtype=float).reshape(len(frames), -1)
    anim = obj.animation_data_create()
    if anim.action is None:
        import bpy

        anim.action = bpy.data.actions.new(f"{obj.name}Action")
    remove_fcurves(obj, data_path)
    for i in range(values.shape[1]):
        fc = anim.action.fcurve_ensure_for_datablock(obj, data_path, index=i, group_name=group)
        fc.keyframe_points.add(len(frames))
        co = np.column_stack((frames, values[:, i])).astype(np.float32).ravel()
        fc.keyframe_points.foreach_set("co", co)
        fc.keyframe_points.foreach_set("interpolation", [1] * len(frames))  # LINEAR
        fc.update()


def remove_fcurves(obj, data_path):
    bag = fcurves(obj)
    for fc in [fc for fc in bag if fc.data_path == data_path]:
        bag.remove(fc)
