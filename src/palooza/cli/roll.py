"""``palooza roll``: procedural rolling of a shot's ball."""

import click
from rich.console import Console

from palooza.cli.options import parse_ranges
from palooza.shot.roll import roll_shot


@click.command("roll")
@click.argument("shot", type=click.Path(dir_okay=False))
@click.option("--ball", required=True, help="Prim path of the ball (any Xformable).")
@click.option("--radius", type=float, default=None,
              help="Ball radius in stage units; default: the UsdGeom.Sphere's radius.")
@click.option("--disable", default="", help="Frames whose rolling step is off, e.g. 30-45,80-90.")
@click.option("--ground", default=None,
              help="Ground mesh prim: roll on its limit surface (normals, air time).")
@click.option("--tolerance", type=float, default=None,
              help="With --ground: gaps above this are air time (no rolling); default: "
                   "1.5 x the stand-in's largest float over the limit surface.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Output layer (.usda/.usdc); it sublayers SHOT.")
def command(shot, ball, radius, disable, ground, tolerance, output):
    """Roll the ball in SHOT from its motion alone and write OUTPUT over SHOT."""
    track, _ = roll_shot(shot, ball, output, radius=radius,
                         disabled=lambda frames: parse_ranges(disable, frames),
                         ground=ground, tolerance=tolerance)
    Console().print(f"rolled {ball} over {len(track.frames)} frames "
                    f"({track.frames[0]:g}-{track.frames[-1]:g}) -> {output}")
