"""``palooza view``: the interactive limit-surface viewer in the browser, served locally."""

import tempfile
import webbrowser
from pathlib import Path

import click
from rich.console import Console

from palooza.demo import scene as demo
from palooza.viewer.scene import export_scene
from palooza.viewer.server import ViewerServer, bundle_files


def _demo_shot(directory):
    """The demo scene's shot, written into ``directory``."""
    return demo.build(Path(directory) / "demo.usda")


def _prim_option(name, default, what):
    """``--NAME PRIM``, defaulting to the demo scene's prim of that role."""
    return click.option(f"--{name}", default=default, show_default=True,
                        help=f"Prim path of {what}.")


@click.command("view")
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
@click.option("--no-browser", is_flag=True, help="Print the URL instead of opening a browser.")
def command(shot, ground, ball, character, contacts, port, no_browser):
    """Show SHOT's ground as its Catmull-Clark limit surface (default: the demo scene)."""
    out = Console(highlight=False)
    bundle = bundle_files()
    with tempfile.TemporaryDirectory(prefix="palooza-view-") as tmp:
        path = shot if shot else _demo_shot(tmp)
        scene = export_scene(
            path, ground=ground, ball=ball, character=character, contacts=list(contacts)
        ).files()
    server = ViewerServer(bundle, scene, port=port)
    try:
        where = path if shot else "the demo scene"
        out.print(f"palooza view: serving {where} at {server.url} (Ctrl-C to stop)", soft_wrap=True)
        if not no_browser:
            webbrowser.open(server.url)
        server.serve_forever()
    except KeyboardInterrupt:
        out.print("palooza view: stopped")
    finally:
        server.close()
