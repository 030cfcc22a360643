"""Progress bars for long per-frame loops, on stderr and only when it is a terminal.

Library loops (reading or authoring every frame of a shot) call :func:`bar`; in
scripts and CI, where stderr is not a terminal, it is a plain pass-through. The
description (it names prims) is shown as it is, never read as rich markup.
"""

from collections.abc import Iterable, Iterator, Sized
from typing import TypeVar, cast

from rich.console import Console
from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn

_console = Console(stderr=True)
MIN_ITEMS = 200
T = TypeVar("T")


def bar(sequence: Iterable[T], description: str, min_items: int = MIN_ITEMS,
        total: int | None = None) -> Iterable[T]:
    """Iterate ``sequence`` with a transient progress bar for long loops: those of at
    least ``min_items`` items (lower it where each item is slow, about 0.1 s). total:
    the item count of a sequence without a length (an iterator of results)."""
    # Without a total, the sequence must have a length (len raises TypeError otherwise).
    total = len(cast(Sized, sequence)) if total is None else total
    if not _console.is_terminal or total < min_items:
        return sequence
    return _shown(sequence, description, total)


def _shown(sequence: Iterable[T], description: str, total: int) -> Iterator[T]:
    columns = (TextColumn("{task.description}", markup=False), BarColumn(),
               TaskProgressColumn(), TimeRemainingColumn())
    with Progress(*columns, console=_console, transient=True) as progress:
        yield from progress.track(sequence, total=total, description=description)
