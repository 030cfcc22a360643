"""``palooza float-report``: how far a ground's stand-in floats above its limit surface."""

import click
from rich.console import Console
from rich.table import Table

from palooza.shot.float_report import float_report, write_height_map


@click.command("float-report")
@click.argument("shot", type=click.Path(dir_okay=False))
@click.option("--ground", required=True, help="Prim path of the ground (a UsdGeom.Mesh).")
@click.option("--frame", type=float, default=None,
              help="Time code to measure at; default: the stage's start.")
@click.option("--density", type=int, default=3, show_default=True,
              help="Samples per triangle side on the stand-in polygons.")
@click.option("--png", type=click.Path(dir_okay=False), default=None,
              help="Write a height-map PNG here.")
def command(shot, ground, frame, density, png):
    """Print the stand-in's height above GROUND's limit surface in SHOT (max, mean, where)."""
    report = float_report(shot, ground, frame=frame, density=density)
    table = Table(title=f"{ground}: stand-in above the limit surface at frame {report.frame:g}")
    for name in ("", "height", "face", "where"):
        table.add_column(name, justify="left" if not name else "right")
    for label, i in (("max", report.highest), ("min", report.lowest)):
        where = ", ".join(f"{x:.4g}" for x in report.points[i])
        table.add_row(label, f"{report.heights[i]:.6g}", str(int(report.face[i])), where)
    table.add_row("mean (area-weighted)", f"{report.mean:.6g}", "", "")
    console = Console(highlight=False, soft_wrap=True)
    console.print(table)
    console.print(f"{len(report.heights)} samples on {len(set(report.face.tolist()))} faces")
    if png:
        write_height_map(report, png)
        console.print(f"height map -> {png}")
