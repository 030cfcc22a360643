"""What the command line prints: results on stdout, errors on stderr.

User text (paths, prim names, file contents quoted in messages) is never read as rich
markup or emoji codes: both consoles print text as it is, which is the one way every
message reaches the terminal.
"""

from typing import Any

from rich.console import Console
from rich.text import Text

_PLAIN: dict[str, Any] = dict(markup=False, emoji=False, highlight=False, soft_wrap=True)
stdout = Console(**_PLAIN)
stderr = Console(stderr=True, **_PLAIN)


def say(*items):
    """Print ``items`` (strings, tables) on stdout, as they are."""
    stdout.print(*items)


def _one_line(message):
    return " ".join(line.strip() for line in str(message).splitlines())


def warning(message):
    """Print ``warning: message`` on stderr as one line."""
    stderr.print(Text.assemble(("warning:", "yellow"), " ", _one_line(message)))


def error(message, hint=None):
    """Print ``error: message`` on stderr as one line (a message's own line breaks become
    spaces), then ``hint`` on a line of its own where given."""
    stderr.print(Text.assemble(("error:", "bold red"), " ", _one_line(message)))
    if hint:
        stderr.print(hint)
