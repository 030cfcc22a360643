"""The ``palooza`` command line: one group over the commands of :mod:`.commands`.

Bad input (:class:`palooza.PaloozaError`) becomes a one-line message on stderr and
exit status 2; nothing is written.
"""

import sys

import click
from rich.console import Console

from palooza import __version__
from palooza.errors import PaloozaError

stderr = Console(stderr=True, highlight=False, soft_wrap=True)


@click.group()
@click.version_option(__version__, package_name="palooza")
def cli():
    """Procedural animation and limit-surface tools for OpenUSD shots."""


def _register():
    from palooza.apps.cli.commands import COMMANDS

    for command in COMMANDS:
        cli.add_command(command)


def main(argv=None):
    """Entry point: run the command line and map bad input to a one-line error."""
    _register()
    try:
        cli.main(args=argv, prog_name="palooza", standalone_mode=False)
    except PaloozaError as exc:
        stderr.print(f"[bold red]error:[/] {exc}")
        sys.exit(2)
    except click.exceptions.Abort:
        stderr.print("[bold red]error:[/] aborted")
        sys.exit(130)
    except click.ClickException as exc:
        stderr.print(f"[bold red]error:[/] {exc.format_message()}")
        sys.exit(exc.exit_code)
