"""``palooza cycle``: link a walk cycle to a character's speed (options shared with retime)."""

import click
from rich.console import Console

from palooza.cli.options import OUTPUT_LAYER, parse_axis
from palooza.shot.cycle import cycle_shot

SHOT = click.argument("shot", type=click.Path(dir_okay=False))
PRIM = click.option("--prim", required=True, help="Prim path of the character.")
STRIDE = click.option("--stride", type=float, required=True,
                       help="Distance travelled in one full cycle (two steps), stage units.")
CYCLE_LENGTH = click.option("--cycle-length", type=float, required=True,
                       help="Frames in one full cycle.")


@click.command("cycle")
@SHOT
@PRIM
@STRIDE
@CYCLE_LENGTH
@click.option("--forward", default="+Z", show_default=True,
              help="The character's forward axis at rest (moving against it runs backwards).")
@click.option("--start", type=float, default=0.0, show_default=True,
              help="Cycle frame shown on the first frame.")
@click.option("--asset", default=None, type=click.Path(dir_okay=False),
              help="Cycle asset (USD) to attach as PRIM/Cycle; default: the animated asset "
                   "already referenced on the character or a child.")
@OUTPUT_LAYER
def command(shot, prim, stride, cycle_length, forward, start, asset, output):
    """Link a walk cycle to the character's speed and write OUTPUT over SHOT.

    A cycle asset (--asset, or one referenced on the character) is played with USD
    value clips; without one the cycle frame is written as palooza:cycleFrame.
    """
    frames, phase, found = cycle_shot(shot, prim, output, stride, cycle_length,
                                      forward=parse_axis(forward, "--forward"), start=start,
                                      asset=asset)
    how = f"value clips of {found[1].path.name} on {found[0]}" if found else \
        "palooza:cycleFrame"
    Console().print(f"linked {prim} over {len(frames)} frames, {phase[-1] - phase[0]:.1f} "
                    f"cycle frames, as {how} -> {output}")
