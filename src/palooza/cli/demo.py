"""``palooza demo``: run every tool on the embedded demo shot."""

import click
from rich.console import Console

from palooza.demo.run import run


@click.command("demo")
@click.option("--out", "out_dir", default="demo-output", show_default=True,
              type=click.Path(file_okay=False), help="Folder for the files written.")
def command(out_dir):
    """Build the demo shot, roll the ball, aim, rig and walk the character, draw a picture."""
    files = run(out_dir)
    console = Console()
    console.print("[bold]palooza demo[/] wrote:")
    for what, path in files.items():
        console.print(f"  {what:8s} {path}")
    console.print(f"open [bold]{files['walking']}[/] in usdview (or any USD app) to play it")
