"""``palooza roll``: procedural rolling of a shot's ball."""

import click
from rich.console import Console

from palooza.cli.options import AIR_TOLERANCE, BALL_RADIUS, OUTPUT_LAYER, parse_ranges
from palooza.shot.roll import roll_shot


@click.command("roll")
@click.argument("shot", type=click.Path(dir_okay=False))
@click.option("--ball", required=True, help="Prim path of the ball (any Xformable).")
@BALL_RADIUS
@click.option("--disable", default="", help="Frames whose rolling step is off, e.g. 30-45,80-90.")
@click.option("--ground", default=None,
              help="Ground mesh prim: roll on its limit surface (normals, air time).")
@AIR_TOLERANCE
@OUTPUT_LAYER
def command(shot, ball, radius, disable, ground, tolerance, output):
    """Roll the ball in SHOT from its motion alone and write OUTPUT over SHOT."""
    track, _ = roll_shot(shot, ball, output, radius=radius,
                         disabled=lambda frames: parse_ranges(disable, frames),
                         ground=ground, tolerance=tolerance)
    Console().print(f"rolled {ball} over {len(track.frames)} frames "
                    f"({track.frames[0]:g}-{track.frames[-1]:g}) -> {output}")
