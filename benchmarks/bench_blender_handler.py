"""Latency of the Blender extension's live roll on a 2,000-frame shot, beside a plain
per-frame Python driver that recomputes the roll from the first frame.

Run with the bpy environment after ``make blender``:
``.venv-blender/bin/python benchmarks/bench_blender_handler.py``. It installs the built
zip into a temporary Blender user folder, as the tests do, and times (time.perf_counter
around the handler) the extension's depsgraph handler after a drag and after a moved
key, and its frame-change handler while scrubbing. Prints a table.
"""

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="palooza-bench-")
import bpy  # noqa: E402
from mathutils import Quaternion, Vector  # noqa: E402

ZIP = Path(__file__).resolve().parents[1] / "dist" / "palooza-0.1.0-linux_x64.zip"
MODULE = "bl_ext.user_default.palooza"
FRAMES = 2000
RADIUS = 0.5


def timed(handlers, name):
    """Replace the extension's handler ``name`` in ``handlers`` by a timing wrapper;
    returns the list its durations (seconds) are appended to."""
    original = next(h for h in handlers if h.__module__.startswith(MODULE) and h.__name__ == name)
    times = []

    def wrapper(scene, depsgraph):
        t = time.perf_counter()
        original(scene, depsgraph)
        times.append(time.perf_counter() - t)

    handlers[handlers.index(original)] = wrapper
    return times


def shot():
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, FRAMES
    bpy.ops.mesh.primitive_uv_sphere_add(radius=RADIUS)
    ball = bpy.context.active_object
    for f in range(1, FRAMES + 1, 10):
        t = f / 100.0
        ball.location = (3.0 * t, 2.0 * (t % 3.0), RADIUS)
        ball.keyframe_insert("location", frame=f)
    scene.frame_set(1)
    bpy.ops.palooza.roll_setup(radius=RADIUS)
    return scene, ball


def driver_roll(curves, frame, start=1):
    """What a per-frame Python driver does today: integrate the roll from the first
    frame up to ``frame``, every time it is evaluated."""
    up = Vector((0.0, 0.0, 1.0))
    q = Quaternion()
    prev = Vector([c.evaluate(start) for c in curves])
    for f in range(start + 1, frame + 1):
        p = Vector([c.evaluate(f) for c in curves])
        d = p - prev
        d -= d.dot(up) * up
        if d.length > 0.0:
            q = Quaternion(up.cross(d).normalized(), d.length / RADIUS) @ q
        prev = p
    return q


def ms(values):
    """Median, 95th percentile and maximum in milliseconds."""
    values = sorted(values)
    p95 = values[min(len(values) - 1, int(0.95 * len(values)))]
    return " | ".join(f"{1e3 * v:.2f}" for v in (statistics.median(values), p95, values[-1]))


def main():
    bpy.ops.extensions.package_install_files(filepath=str(ZIP), repo="user_default",
                                             enable_on_install=True)
    scene, ball = shot()
    depsgraph_times = timed(bpy.app.handlers.depsgraph_update_post, "on_depsgraph_update")
    frame_times = timed(bpy.app.handlers.frame_change_post, "on_frame_change")
    rows = []
    for frame in (2, 1000, 1990):
        scene.frame_set(frame)
        samples = []
        for i in range(30):
            ball.location.x += 0.01 * (-1) ** i
            depsgraph_times.clear()
            bpy.context.view_layer.update()
            samples.append(depsgraph_times[0])
        rows.append((f"drag the ball at frame {frame} (edit + write)", ms(samples)))
        after = []
        for i in range(10):
            ball.location.x += 0.01 * (-1) ** i
            bpy.context.view_layer.update()
            frame_times.clear()
            scene.frame_set(frame + 1)
            after.append(frame_times[0])
            scene.frame_set(frame)
        rows.append((f"next frame after that drag (re-integrates frames >= {frame})", ms(after)))
    bag = ball.animation_data.action.layers[0].strips[0].channelbags[0]
    key = bag.fcurves.find("location", index=0).keyframe_points[100]  # frame 1001
    samples = []
    for i in range(10):
        key.co.y += 0.05 * (-1) ** i
        depsgraph_times.clear()
        bpy.context.view_layer.update()
        samples.append(depsgraph_times[0])
    rows.append(("move a key at frame 1001 (resample + edit)", ms(samples)))
    frame_times.clear()
    for f in range(1, FRAMES + 1):
        scene.frame_set(f)
    rows.append((f"scrub {FRAMES} frames, per frame", ms(frame_times)))
    curves = [bag.fcurves.find("location", index=i) for i in range(3)]
    for frame in (1000, 2000):
        samples = []
        for _ in range(3):
            t = time.perf_counter()
            q = driver_roll(curves, frame)
            samples.append(time.perf_counter() - t)
        rows.append((f"plain Python driver at frame {frame} (from frame 1)", ms(samples)))
    scene.frame_set(2000)
    ours = Quaternion(ball.rotation_quaternion)
    gap = min((ours - q).magnitude, (ours + q).magnitude)
    print(f"bpy {bpy.app.version_string}, Python {sys.version.split()[0]}, {FRAMES} frames; "
          f"driver and live roll agree to {gap:.1e} at frame 2000")
    print("| in the handler, ms | median | p95 | max |")
    print("| --- | --- | --- | --- |")
    for name, value in rows:
        print(f"| {name} | {value} |")


if __name__ == "__main__":
    main()
