"""The ``palooza`` command line: one group over the commands of :mod:`.commands`.

:func:`main` is the one place that guards every command: bad input
(:class:`palooza.PaloozaError`), usage errors, OS and USD errors and numerical
failures become one line on stderr and exit status 2 (usage errors keep click's
"Try ... --help" hint on a second line); SIGINT, SIGTERM and SIGHUP remove any output
being written and exit 128 + the signal; anything else is an internal error, one line
and exit 1 (``PALOOZA_TRACEBACK=1`` shows the traceback).
"""

import os
import sys
import warnings

import click
from pxr import Tf, UsdUtils

from palooza import limits
from palooza.apps.cli.output import error, warning
from palooza.errors import PaloozaError
from palooza.io import atomic

TRACEBACK = "PALOOZA_TRACEBACK"


def _set_budget(ctx, param, value):
    if value is not None:
        try:
            limits.set_budget(limits.parse_size(value))
        except PaloozaError as exc:
            raise click.BadParameter(str(exc), ctx, param) from None


@click.group()
@click.version_option(package_name="palooza")
@click.option("--max-memory", metavar="SIZE", callback=_set_budget, expose_value=False,
              help=f"Memory budget for one command, e.g. 8G (default "
                   f"{limits.format_size(limits.DEFAULT_BUDGET)}, or ${limits.ENVIRONMENT}); "
                   f"work estimated to need more is refused before it starts.")
def cli():
    """Procedural animation and limit-surface tools for OpenUSD shots."""


def _register():
    from palooza.apps.cli.commands import COMMANDS

    for command in COMMANDS:
        cli.add_command(command)


def _help_hint(exc):
    """Click's hint under a usage error: ``Try 'palooza roll --help' for help.``"""
    ctx = exc.ctx
    if ctx is None or not ctx.command.get_help_option(ctx):
        return None
    return f"Try '{ctx.command_path} {ctx.help_option_names[0]}' for help."


def _os_error(exc):
    where = exc.filename if exc.filename is not None else None
    reason = exc.strerror or str(exc)
    return f"{where}: {reason}" if where else reason


def _run(argv):
    """Run the command line; returns the exit status, having reported any failure."""
    try:
        cli.main(args=argv, prog_name="palooza", standalone_mode=False)
    except atomic.Interrupted as exc:
        error(f"interrupted ({exc}); nothing was left half-written")
        return exc.exit_status
    except click.exceptions.Abort:
        error("aborted")
        return 130
    except click.UsageError as exc:
        error(exc.format_message(), _help_hint(exc))
        return exc.exit_code
    except click.ClickException as exc:
        error(exc.format_message())
        return exc.exit_code
    except PaloozaError as exc:
        error(str(exc))
        return 2
    except OSError as exc:
        error(_os_error(exc))
        return 2
    except Tf.ErrorException as exc:
        from palooza.usd.stage import first_line

        error(f"USD: {first_line(exc)}")
        return 2
    except MemoryError:
        error(f"out of memory: lower the work, or the budget (palooza --max-memory, "
              f"{limits.ENVIRONMENT}) so that it is refused before it starts")
        return 2
    except RuntimeWarning as exc:
        error(f"numerical failure ({exc}): an input is out of the range palooza computes in")
        return 2
    except Exception as exc:
        if os.environ.get(TRACEBACK):
            raise
        error(f"internal error: {type(exc).__name__}: {exc} (please report it; "
              f"{TRACEBACK}=1 shows where)")
        return 1
    return 0


def main(argv=None):
    """Entry point: run the command line, map every failure to one line and a status."""
    _register()
    limits.set_budget(None)  # --max-memory applies to this run only
    # A RuntimeWarning (overflow, invalid value) means a result would be silently wrong:
    # it stops the command instead of printing a warning before a bad result.
    # USD's own diagnostics are collected rather than printed as they happen: after a
    # failure the error line says what matters; after a success each is one line.
    usd_diagnostics = UsdUtils.CoalescingDiagnosticDelegate()
    with atomic.handle_signals(), warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        status = _run(argv)
    if status == 0:
        for text in dict.fromkeys(d.commentary for d in
                                  usd_diagnostics.TakeUncoalescedDiagnostics()):
            warning(f"USD: {text}")
    del usd_diagnostics
    sys.exit(status)
