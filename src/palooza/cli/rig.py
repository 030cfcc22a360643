"""``palooza rig``: the character rides the ball, hands and feet on the inner shell."""

import math

import click
from rich.console import Console

from palooza.cli.options import BALL_RADIUS, OUTPUT_LAYER, parse_ranges, parse_vector
from palooza.errors import PaloozaError
from palooza.shot.rig import GuideSpec, rig_shot


def parse_guide(text, rolls):
    """``PRIM`` or ``PRIM@AZ,EL`` (degrees, character space) into a GuideSpec."""
    prim, _, angles = text.partition("@")
    placement = None
    if angles:
        try:
            az, el = (float(a) for a in angles.split(","))
        except ValueError:
            raise PaloozaError(f"bad guide {text!r}: expected PRIM@AZIMUTH,ELEVATION") from None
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
@click.argument("shot", type=click.Path(dir_okay=False))
@click.option("--ball", required=True, help="Prim path of the (rolled) ball.")
@click.option("--character", required=True, help="Prim path of the character's root.")
@click.option("--guide", "guides", multiple=True,
              help="Hand/foot prim to keep on the inner shell: PRIM or PRIM@AZ,EL (degrees).")
@click.option("--roll", "rolls", multiple=True,
              help="PRIM=RANGES: frames on which that guide rolls with the ball (else slides).")
@click.option("--offset", default=None, help="Character root minus ball centre, x,y,z.")
@click.option("--thickness", type=float, default=None,
              help="Shell thickness in stage units (default 2 cm).")
@BALL_RADIUS
@OUTPUT_LAYER
def command(shot, ball, character, guides, rolls, offset, thickness, radius, output):
    """Make CHARACTER follow BALL and keep its guides on the shell; write OUTPUT over SHOT."""
    roll_ranges = parse_rolls(rolls)
    unknown = set(roll_ranges) - set(g.partition("@")[0] for g in guides)
    if unknown:
        raise PaloozaError(f"--roll names prims that are not guides: {', '.join(sorted(unknown))}")
    specs = [parse_guide(g, roll_ranges) for g in guides]
    offset = None if offset is None else parse_vector(offset, "--offset")
    tracks = rig_shot(shot, ball, character, output, specs, offset=offset,
                      thickness=thickness, radius=radius)
    Console().print(f"rigged {character} in {ball} with {len(tracks)} guides -> {output}")
