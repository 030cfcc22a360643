"""``palooza contact``: put a shot's ball and feet on the ground's limit surface."""

import click
from rich.console import Console

from palooza.cli.options import AIR_TOLERANCE, BALL_RADIUS, OUTPUT_LAYER
from palooza.shot.contact import contact_shot


@click.command("contact")
@click.argument("shot", type=click.Path(dir_okay=False))
@click.option("--ground", required=True, help="Prim path of the ground (a UsdGeom.Mesh).")
@click.option("--ball", default=None, help="Prim path of the ball to rest on the ground.")
@BALL_RADIUS
@click.option("--feet", default="", help="Contact points to put on the ground: /a,/b.")
@AIR_TOLERANCE
@OUTPUT_LAYER
def command(shot, ground, ball, radius, feet, tolerance, output):
    """Move the ball and feet in SHOT onto GROUND's limit surface; write OUTPUT over SHOT."""
    feet = [p.strip() for p in feet.split(",") if p.strip()]
    corrections = contact_shot(shot, ground, output, ball_path=ball, feet=feet, radius=radius,
                               tolerance=tolerance)
    console = Console(highlight=False, soft_wrap=True)
    for c in corrections:
        (up, up_at), (down, down_at) = c.largest_float, c.largest_sink
        console.print(f"{c.path}: {int(c.moved.sum())} of {len(c.frames)} frames put on the "
                      f"limit surface ({int((~c.moved).sum())} in the air); largest float "
                      f"corrected {up:.6g} (frame {up_at:g}), deepest sink {down:.6g} "
                      f"(frame {down_at:g})")
    console.print(f"-> {output}")
