"""The ``palooza`` commands, one function each: parse options, call the shot job, report.

No solver logic lives here: each command turns its options into the arguments of a job
in :mod:`palooza.shot` (or a front-end: the demo, the viewer) and prints what it did.
"""

import json
import math
import tempfile
import time
import webbrowser
from pathlib import Path

import click
from rich.table import Table

from palooza.apps import batch
from palooza.apps.cli.options import (
    AIR_TOLERANCE,
    BALL_RADIUS,
    COUNT,
    CYCLE_LENGTH,
    FINITE,
    MIN_SPEED,
    NON_NEGATIVE,
    OUTPUT_LAYER,
    PRIM,
    SHOT,
    STRIDE,
    parse_axis,
    parse_numbers,
    parse_ranges,
    parse_vector,
)
from palooza.apps.cli.output import say, warning
from palooza.apps.cli.report import FRAMES, reported, up_to_date
from palooza.apps.demo import scene as demo
from palooza.apps.demo.run import run as run_demo
from palooza.apps.render import frame_files, render_sheet
from palooza.apps.viewer.scene import export_scene
from palooza.apps.viewer.server import HOST, ViewerServer, bundle_files, is_loopback
from palooza.apps.viewer.watch import ShotWatcher, version_file
from palooza.dent import DEFAULT, METHODS
from palooza.errors import PaloozaError
from palooza.io.atomic import Interrupted, deliver_held
from palooza.shot.contact import contact_shot
from palooza.shot.cycle import cycle_shot, retime_shot
from palooza.shot.dent import dent_file
from palooza.shot.float_report import float_series
from palooza.shot.orient import orient_shot
from palooza.shot.rig import GuideSpec, rig_shot
from palooza.shot.roll import roll_shot
from palooza.usd.frames import FrameRange


@click.command("roll")
@reported()
@SHOT
@click.option("--ball", required=True, help="Prim path of the ball (any Xformable).")
@BALL_RADIUS
@click.option("--disable", default="", help="Frames whose rolling step is off, e.g. 30-45,80-90.")
@click.option("--ground", default=None,
              help="Ground mesh prim: roll on its limit surface (normals, air time).")
@AIR_TOLERANCE
@FRAMES
@OUTPUT_LAYER
def roll_command(run, shot, ball, radius, disable, ground, tolerance, frames, output):
    """Roll the ball in SHOT from its motion alone and write OUTPUT over SHOT."""
    track, _ = roll_shot(shot, ball, output, radius=radius,
                         disabled=lambda frames: parse_ranges(disable, frames),
                         ground=ground, tolerance=tolerance, frames=frames,
                         layer_data=run.layer_data)
    run.wrote(output)
    written = run.frames(track.written_frames)
    say(f"rolled {ball} over {len(written)} frames "
        f"({written[0]:g}-{written[-1]:g}) -> {output}")


def parse_guide(text, rolls):
    """``PRIM`` or ``PRIM@AZ,EL`` (degrees, character space) into a GuideSpec."""
    prim, _, angles = text.partition("@")
    placement = None
    if angles:
        az, el = parse_numbers(angles, f"guide {text!r}: PRIM@AZIMUTH,ELEVATION", 2)
        placement = (math.radians(az), math.radians(el))
    ranges = rolls.get(prim, "")
    return GuideSpec(prim, placement, lambda frames: parse_ranges(ranges, frames))


def parse_rolls(items):
    """``PRIM=RANGES`` pairs into a dict."""
    out = {}
    for item in items:
        prim, sep, ranges = item.partition("=")
        if not sep:
            raise PaloozaError(f"bad --roll {item!r}: expected PRIM=30-45,80-90")
        out[prim] = ranges
    return out


@click.command("rig")
@reported()
@SHOT
@click.option("--ball", required=True, help="Prim path of the (rolled) ball.")
@click.option("--character", required=True, help="Prim path of the character's root.")
@click.option("--guide", "guides", multiple=True,
              help="Hand/foot prim to keep on the inner shell: PRIM or PRIM@AZ,EL (degrees).")
@click.option("--roll", "rolls", multiple=True,
              help="PRIM=RANGES: frames on which that guide rolls with the ball (else slides).")
@click.option("--offset", default=None, help="Character root minus ball centre, x,y,z.")
@click.option("--thickness", type=NON_NEGATIVE, default=None,
              help="Shell thickness in stage units (default 2 cm).")
@BALL_RADIUS
@FRAMES
@OUTPUT_LAYER
def rig_command(run, shot, ball, character, guides, rolls, offset, thickness, radius, frames,
                output):
    """Make CHARACTER follow BALL and keep its guides on the shell; write OUTPUT over SHOT."""
    roll_ranges = parse_rolls(rolls)
    unknown = set(roll_ranges) - set(g.partition("@")[0] for g in guides)
    if unknown:
        raise PaloozaError(f"--roll names prims that are not guides: {', '.join(sorted(unknown))}")
    specs = [parse_guide(g, roll_ranges) for g in guides]
    offset = None if offset is None else parse_vector(offset, "--offset")
    tracks = rig_shot(shot, ball, character, output, specs, offset=offset,
                      thickness=thickness, radius=radius, frames=frames,
                      layer_data=run.layer_data)
    run.wrote(output)
    run.figure("guides", len(tracks))
    say(f"rigged {character} in {ball} with {len(tracks)} guides -> {output}")


@click.command("orient")
@reported()
@SHOT
@click.option("--prim", required=True, help="Prim path of the character (any Xformable).")
@click.option("--forward", default="+Z", show_default=True,
              help="The character's forward axis at rest: +X, -Z, ... or x,y,z.")
@click.option("--ball", default=None, help="Aim along this ball's motion instead.")
@MIN_SPEED
@click.option("--smoothing", type=NON_NEGATIVE, default=0.0, show_default=True,
              help="Centred Gaussian smoothing of the velocity, in frames.")
@FRAMES
@OUTPUT_LAYER
def orient_command(run, shot, prim, forward, ball, min_speed, smoothing, frames, output):
    """Orient the character in SHOT along its motion and write OUTPUT over SHOT."""
    track, _ = orient_shot(shot, prim, output, forward=parse_axis(forward, "--forward"),
                           ball=ball, min_speed=min_speed, smoothing=smoothing,
                           frames=frames, layer_data=run.layer_data)
    run.wrote(output)
    written = run.frames(track.written_frames)
    say(f"oriented {prim} over {len(written)} frames "
        f"({written[0]:g}-{written[-1]:g}) -> {output}")


@click.command("cycle")
@reported()
@SHOT
@PRIM
@STRIDE
@CYCLE_LENGTH
@click.option("--forward", default="+Z", show_default=True,
              help="The character's forward axis at rest (moving against it runs backwards).")
@click.option("--start", type=FINITE, default=0.0, show_default=True,
              help="Cycle frame shown on the first frame.")
@click.option("--asset", default=None, type=click.Path(dir_okay=False),
              help="Cycle asset (USD) to attach as PRIM/Cycle; default: the animated asset "
                   "already referenced on the character or a child.")
@FRAMES
@OUTPUT_LAYER
def cycle_command(run, shot, prim, stride, cycle_length, forward, start, asset, frames, output):
    """Link a walk cycle to the character's speed and write OUTPUT over SHOT.

    A cycle asset (--asset, or one referenced on the character) is played with USD
    value clips; without one the cycle frame is written as palooza:cycleFrame.
    """
    frames, phase, found = cycle_shot(shot, prim, output, stride, cycle_length,
                                      forward=parse_axis(forward, "--forward"), start=start,
                                      asset=asset, frames=frames, layer_data=run.layer_data)
    run.wrote(output)
    run.series("cycle frame", run.frames(frames), phase % cycle_length, "frames")
    how = f"value clips of {found[1].path.name} on {found[0]}" if found else \
        "palooza:cycleFrame"
    say(f"linked {prim} over {len(frames)} frames, {phase[-1] - phase[0]:.1f} "
                    f"cycle frames, as {how} -> {output}")


@click.command("retime")
@reported()
@SHOT
@PRIM
@STRIDE
@CYCLE_LENGTH
@click.option("--ease", type=NON_NEGATIVE, default=0.0, show_default=True,
              help="Frames of ease in and out at each start and stop.")
@MIN_SPEED
@FRAMES
@OUTPUT_LAYER
def retime_command(run, shot, prim, stride, cycle_length, ease, min_speed, frames, output):
    """Retime the character's blocking to the cycle's natural speed; write OUTPUT over SHOT."""
    frames, source = retime_shot(shot, prim, output, stride, cycle_length, ease=ease,
                                 min_speed=min_speed, frames=frames, layer_data=run.layer_data)
    run.wrote(output)
    run.series("source time", run.frames(frames), source, "frames")
    say(f"retimed {prim}: {source[-1] - source[0] + 1:g} source frames -> "
                    f"{len(frames)} frames ({frames[0]:g}-{frames[-1]:g}) -> {output}")


@click.command("contact")
@reported(check="the largest gap corrected (float or sink)")
@SHOT
@click.option("--ground", required=True, help="Prim path of the ground (a UsdGeom.Mesh).")
@click.option("--ball", default=None, help="Prim path of the ball to rest on the ground.")
@BALL_RADIUS
@click.option("--feet", default="", help="Contact points to put on the ground: /a,/b.")
@AIR_TOLERANCE
@FRAMES
@OUTPUT_LAYER
def contact_command(run, shot, ground, ball, radius, feet, tolerance, frames, output):
    """Move the ball and feet in SHOT onto GROUND's limit surface; write OUTPUT over SHOT."""
    feet = [p.strip() for p in feet.split(",") if p.strip()]
    corrections = contact_shot(shot, ground, output, ball_path=ball, feet=feet, radius=radius,
                               tolerance=tolerance, frames=frames, layer_data=run.layer_data)
    run.wrote(output)
    for c in corrections:
        run.contact(c)
        (up, up_at), (down, down_at) = c.largest_float, c.largest_sink
        say(f"{c.path}: {int(c.moved.sum())} of {len(c.frames)} frames put on the "
                      f"limit surface ({int((~c.moved).sum())} in the air); largest float "
                      f"corrected {up:.6g} (frame {up_at:g}), deepest sink {down:.6g} "
                      f"(frame {down_at:g})")
    say(f"-> {output}")


@click.command("float-report")
@reported(outputs=("png",), check="the stand-in's largest height above the limit surface")
@SHOT
@click.option("--ground", required=True, help="Prim path of the ground (a UsdGeom.Mesh).")
@click.option("--frame", type=FINITE, default=None,
              help="Time code to measure at; default: the stage's start.")
@FRAMES
@click.option("--density", type=COUNT, default=3, show_default=True,
              help="Samples per triangle side on the stand-in polygons.")
@click.option("--png", type=click.Path(dir_okay=False), default=None,
              help="Write a height-map PNG here (of the highest-floating frame).")
def float_report_command(run, shot, ground, frame, frames, density, png):
    """Print the stand-in's height above GROUND's limit surface in SHOT (max, mean, where).

    With --frames, every frame of the range is measured and the table shows the frame
    where the stand-in floats highest.
    """
    if frame is not None and frames is not None:
        raise PaloozaError("give --frame or --frames, not both")
    reports = float_series(shot, ground, frames if frames is not None else [frame],
                           png=png, density=density)
    report = run.floats(reports)
    table = Table(title=f"{ground}: stand-in above the limit surface at frame {report.frame:g}")
    for name in ("", "height", "face", "where"):
        table.add_column(name, justify="left" if not name else "right")
    for label, i in (("max", report.highest), ("min", report.lowest)):
        where = ", ".join(f"{x:.4g}" for x in report.points[i])
        table.add_row(label, f"{report.heights[i]:.6g}", str(int(report.face[i])), where)
    table.add_row("mean (area-weighted)", f"{report.mean:.6g}", "", "")
    say(table)
    say(f"{len(report.heights)} samples on {len(set(report.face.tolist()))} faces")
    if png:
        run.wrote(png)
        say(f"height map -> {png}")


@click.command("dent")
@reported(inputs=("mesh", "region", "rest"))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output: a new .obj/.ply, or for USD a layer (.usda/.usdc) over MESH.")
@click.option("--region", required=True,
              help="Vertex-index file (one index, or 'index weight', per line) or, for USD, "
                   "a per-vertex primvar of weights, e.g. primvars:palooza:dentMask.")
@click.option("--prim", default=None, help="USD: prim path of the mesh (default: the only one).")
@click.option("--method", type=click.Choice(list(METHODS)), default=DEFAULT, show_default=True,
              help="Pulling method (see the README's dent methods; deltamush needs --rest).")
@click.option("--iterations", type=COUNT, default=None,
              help="The method's iteration count (default: its own).")
@click.option("--rest", default=None, type=click.Path(dir_okay=False),
              help="The rest (bind) pose: an OBJ/PLY with MESH's vertices; its detail is kept.")
@FRAMES
def dent_command(run, mesh, output, region, prim, method, iterations, rest, frames):
    """Pull the dents out of REGION of MESH and write OUTPUT; MESH is never modified."""
    dented = dent_file(mesh, output, region, prim_path=prim, method=method,
                       iterations=iterations, rest=rest, frames=frames,
                       layer_data=run.layer_data)
    run.wrote(output)
    run.dent(dented)
    n, k, count = dented.vertices, dented.region, dented.frames
    say(f"pulled {k} of {n} vertices with {method} over {count} "
        f"frame{'s' if count != 1 else ''} -> {output}; the region moved at most "
        f"{dented.largest.max():.6g}")


@click.command("demo")
@reported(outputs=())
@click.option("--out", "out_dir", default="demo-output", show_default=True,
              type=click.Path(file_okay=False), help="Folder for the files written.")
@click.option("--force", is_flag=True, help="Write into OUT even if it holds files already.")
def demo_command(run, out_dir, force):
    """Build the demo shot, roll the ball, aim, rig and walk the character, draw a picture."""
    out = Path(out_dir)
    if not force and out.is_dir() and any(out.iterdir()):
        raise PaloozaError(f"{out}: the folder is not empty; its files would be replaced "
                           "(pass --force to write there anyway)")
    files = run_demo(out)
    run.wrote(*files.values())
    say("palooza demo wrote:")
    for what, path in files.items():
        say(f"  {what:8s} {path}")
    say(f"open {files['walking']} in usdview (or any USD app) to play it")


def _demo_shot(directory):
    """The demo scene's shot, written into ``directory``."""
    return demo.build(Path(directory) / "demo.usda")


def _prim_option(name, default, what):
    """``--NAME PRIM``, defaulting to the demo scene's prim of that role."""
    return click.option(f"--{name}", default=default, show_default=True,
                        help=f"Prim path of {what}.")


@click.command("view")
@reported(inputs=("shot",), outputs=(), skip=False)
@click.argument("shot", required=False, type=click.Path(dir_okay=False))
@_prim_option("ground", demo.GROUND, "the ground UsdGeom.Mesh, drawn as its limit surface")
@_prim_option("ball", demo.BALL, "the ball (skipped if the stage has none)")
@_prim_option("character", demo.CHARACTER,
              "the character stand-in (skipped if the stage has none)")
@click.option(
    "--contact",
    "contacts",
    multiple=True,
    help="Prim whose lowest point should touch the ground (repeatable); "
    "default: the character's prims named like feet.",
)
@click.option("--port", type=click.IntRange(0, 65535), default=0, help="Port; default: a free one.")
@click.option("--host", default=HOST, show_default=True,
              help="Address to listen on; anything but loopback is reachable from the network.")
@click.option("--no-browser", is_flag=True, help="Print the URL instead of opening a browser.")
@click.option("--watch", is_flag=True,
              help="Reload the page by itself when the shot changes on disk (else its reload "
                   "button says so).")
def view_command(run, shot, ground, ball, character, contacts, port, host, no_browser, watch):
    """Show SHOT's ground as its Catmull-Clark limit surface (default: the demo scene).

    With --report, the report is written once the scene is served (its address among
    the figures) and again when the server stops.
    """
    bundle = bundle_files()

    def export(path):
        return export_scene(path, ground=ground, ball=ball, character=character,
                            contacts=list(contacts)).files()

    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="palooza-view-") as tmp:
        path = shot if shot else _demo_shot(tmp)
        scene = export(path)
    run.timing("export_s", time.perf_counter() - start)
    run.figure("scene", _scene_figures(shot, scene))
    scene["version.json"] = version_file(0, watch)
    if not is_loopback(host):
        message = (f"listening on {host}: anyone who can reach this machine can see the "
                   "shot (over SSH, tunnel to 127.0.0.1 instead)")
        warning(message)
        run.warn(message)
    server = ViewerServer(bundle, scene, port=port, host=host)

    def tell(message):
        say(f"palooza view: {message}")
        if message.startswith("not reloaded"):
            run.warn(message)

    watcher = ShotWatcher(shot, lambda: export(shot), server, auto=watch,
                          report=tell).start() if shot else None
    run.figure("served", {"url": server.url, "host": host, "port": server.port,
                          "serving": True, "reloads": 0})
    run.save()
    try:
        deliver_held()  # the demo shot written above held signals back
        where = path if shot else "the demo scene"
        say(f"palooza view: serving {where} at {server.url} (Ctrl-C to stop)")
        if not no_browser:
            webbrowser.open(server.url)
        server.serve_forever()
    except (KeyboardInterrupt, Interrupted):
        say("palooza view: stopped")
    finally:
        if watcher is not None:
            watcher.stop()
        server.close()
        run.figure("served", {**run.figures["served"], "serving": False,
                              "reloads": watcher.version if watcher else 0})


def _scene_figures(shot, scene):
    """What ``palooza view`` exported: the shot (None: the demo scene), its frames, the
    shapes, contacts and cameras drawn, and the bytes of each scene file."""
    meta = json.loads(scene["scene.json"])
    frames = meta["frames"]
    return {"shot": shot, "frames": len(frames), "frame_range": [frames[0], frames[-1]],
            "shapes": len(meta["shapes"]), "contacts": [c["name"] for c in meta["contacts"]],
            "cameras": len(meta["cameras"]),
            "bytes": {name: len(data) for name, data in sorted(scene.items())}}


@click.command("render")
@reported(inputs=("shot",), outputs=("output", "frame_dir"), skip=False)
@SHOT
@_prim_option("ground", demo.GROUND, "the ground UsdGeom.Mesh, drawn as its limit surface")
@_prim_option("ball", demo.BALL, "the ball (skipped if the stage has none)")
@_prim_option("character", demo.CHARACTER, "the character (skipped if the stage has none)")
@click.option("--frames", default=None,
              help="A-B[xSTEP] (e.g. 1001-1096x8); default: 12 frames across the shot.")
@click.option("--camera", default=None,
              help="UsdGeom.Camera prim to look through; default: the shot's first camera, "
                   "else a framing camera.")
@click.option("--contact", "contacts", multiple=True,
              help="Prim whose lowest point should touch the ground (repeatable); "
                   "default: the character's prims named like feet.")
@click.option("--columns", type=click.IntRange(min=1), default=4, show_default=True)
@click.option("--frame-dir", type=click.Path(file_okay=False), default=None,
              help="Also write each frame as a numbered PNG into this folder.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="The contact sheet PNG to write.")
def render_command(run, shot, ground, ball, character, frames, camera, contacts, columns,
                   frame_dir, output):
    """Draw a contact sheet of SHOT in software: limit surface, ball, character, gaps.

    With --report, the report lists the sheet and each frame's PNG, the frames drawn and
    each contact's gap to the limit surface per frame.
    """
    pictures = render_sheet(shot, output, ground, ball=ball, character=character,
                            frames=None if frames is None else FrameRange.parse(frames).times(),
                            camera=camera, contacts=list(contacts) or None, columns=columns,
                            frame_dir=frame_dir)
    run.wrote(output, *(frame_files(shot, frame_dir, pictures.frames) if frame_dir else ()))
    run.pictures(pictures)
    f = pictures.frames
    say(f"drew {len(f)} frames ({f[0]:g}-{f[-1]:g}) through "
        f"{pictures.camera or 'a framing camera'} -> {output}")
class BatchFailed(click.ClickException):
    """Some step of a batch failed: the others ran, the report says which; exit 1."""

    exit_code = 1


@click.command("batch")
@click.argument("plan", type=click.Path(dir_okay=False))
@click.option("--scheduler", default=None,
              help="Address of a running Dask scheduler (tcp://host:8786); this palooza is "
                   "shipped to its workers. Default: a LocalCluster on this machine.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="LocalCluster worker processes (default: one per core).")
@click.option("--force", is_flag=True, help="Run every step, even those up to date.")
@click.option("--report", type=click.Path(dir_okay=False), default=None,
              help="Write the combined JSON report here (an HTML page goes beside it; schema "
                   "palooza.batch-report/1); default: the plan's report, batch-report.json "
                   "beside the plan.")
def batch_command(plan, scheduler, workers, force, report):
    """Run PLAN (TOML: shots, output template, [[step]] tables) on Dask distributed."""
    from palooza.apps.cli import main

    loaded = batch.load_plan(plan, COMMANDS)
    say(f"{len(loaded.shots)} shots x {len(loaded.steps)} steps")
    results, seconds, n = batch.run_plan(loaded, main, up_to_date, scheduler=scheduler,
                                         workers=workers, force=force)
    for r in results:
        if r.status not in ("ok", "up-to-date", "blocked"):
            say(f"{Path(r.shot).name} {r.step}: {r.status}: {r.error}")
    counts = {}
    for r in results:
        counts[r.status] = counts.get(r.status, 0) + 1
    json_path, page = batch.write_report(loaded, results, seconds, n, report)
    where = f"on {n} workers" if n else "with no cluster started"
    say(f"{', '.join(f'{v} {k}' for k, v in sorted(counts.items()))} in "
        f"{seconds:.1f} s {where} -> {json_path}, {page}")
    failed = sorted({Path(r.shot).name for r in results if r.status not in ("ok", "up-to-date")})
    if failed:
        raise BatchFailed(f"{len(failed)} of {len(loaded.shots)} shots failed: "
                          f"{', '.join(failed[:5])}{' ...' if len(failed) > 5 else ''}")


COMMANDS = (roll_command, rig_command, orient_command, cycle_command, retime_command,
            contact_command, float_report_command, dent_command, demo_command, view_command,
            render_command, batch_command)
