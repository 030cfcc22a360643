"""``palooza retime``: retime a character's blocking to a walk cycle's natural speed."""

import click
from rich.console import Console

from palooza.cli.cycle import CYCLE_LENGTH, PRIM, SHOT, STRIDE
from palooza.cli.options import OUTPUT_LAYER
from palooza.shot.cycle import retime_shot


@click.command("retime")
@SHOT
@PRIM
@STRIDE
@CYCLE_LENGTH
@click.option("--ease", type=float, default=0.0, show_default=True,
              help="Frames of ease in and out at each start and stop.")
@click.option("--min-speed", type=float, default=None,
              help="Source frames moving less than this are holds (units per frame).")
@OUTPUT_LAYER
def command(shot, prim, stride, cycle_length, ease, min_speed, output):
    """Retime the character's blocking to the cycle's natural speed; write OUTPUT over SHOT."""
    frames, source = retime_shot(shot, prim, output, stride, cycle_length, ease=ease,
                                 min_speed=min_speed)
    Console().print(f"retimed {prim}: {source[-1] - source[0] + 1:g} source frames -> "
                    f"{len(frames)} frames ({frames[0]:g}-{frames[-1]:g}) -> {output}")
