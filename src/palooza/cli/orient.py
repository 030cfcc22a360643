"""``palooza orient``: aim a shot's character along its path."""

import click
from rich.console import Console

from palooza.cli.options import OUTPUT_LAYER, parse_axis
from palooza.shot.orient import orient_shot


@click.command("orient")
@click.argument("shot", type=click.Path(dir_okay=False))
@click.option("--prim", required=True, help="Prim path of the character (any Xformable).")
@click.option("--forward", default="+Z", show_default=True,
              help="The character's forward axis at rest: +X, -Z, ... or x,y,z.")
@click.option("--ball", default=None, help="Aim along this ball's motion instead.")
@click.option("--min-speed", type=float, default=None,
              help="Hold the heading below this speed (units per frame).")
@click.option("--smoothing", type=float, default=0.0, show_default=True,
              help="Centred Gaussian smoothing of the velocity, in frames.")
@OUTPUT_LAYER
def command(shot, prim, forward, ball, min_speed, smoothing, output):
    """Orient the character in SHOT along its motion and write OUTPUT over SHOT."""
    track, _ = orient_shot(shot, prim, output, forward=parse_axis(forward, "--forward"),
                           ball=ball, min_speed=min_speed, smoothing=smoothing)
    Console().print(f"oriented {prim} over {len(track.frames)} frames "
                    f"({track.frames[0]:g}-{track.frames[-1]:g}) -> {output}")
