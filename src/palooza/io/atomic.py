"""Write-then-rename output: a failed or interrupted write leaves no file at the target.

The temporary file sits beside the target (same filesystem, so the rename is atomic)
and keeps the target's extension, since writers such as USD pick the format from it.
It gets the mode the target would get from a plain ``open``: a replaced file keeps its
mode, a new one gets 0666 less the umask. No output may be one of the job's inputs.

Under :func:`handle_signals` (the command line), SIGINT, SIGTERM and SIGHUP raise
:class:`Interrupted` in the main thread, so a write in progress is removed like any
failed one; a signal that arrives once an output has been renamed into place is held
back until the next write starts, so a complete file is never reported as a failure.
"""

import contextlib
import os
import signal
import stat
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import FrameType

from palooza.errors import PaloozaError

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                if hasattr(signal, name))


class Interrupted(BaseException):  # noqa: N818  (like KeyboardInterrupt, not an error)
    """A terminating signal arrived; ``exit_status`` is 128 + its number."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.exit_status = 128 + signum


class _Signals:
    """Whether signals are handled here, and one held back after a completed write."""

    active = False
    holding = False
    pending: int | None = None


def _on_signal(signum: int, frame: FrameType | None) -> None:
    if _Signals.holding:
        _Signals.pending = signum
        return
    raise Interrupted(signum)


@contextlib.contextmanager
def handle_signals() -> Iterator[None]:
    """Turn SIGINT, SIGTERM and SIGHUP into :class:`Interrupted` for the body (main
    thread only; in another thread, a Dask worker running ``palooza batch`` steps,
    it handles nothing: Python delivers signals to the main thread only, and only it may
    set handlers). A signal held back after the body's last write is dropped: the body
    finished, and its outputs are complete."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _on_signal) for s in SIGNALS}
    _Signals.active, _Signals.holding, _Signals.pending = True, False, None
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        _Signals.active = _Signals.holding = False


def deliver_held() -> None:
    """Stop holding signals back; raise the one that arrived meanwhile. A command that
    goes on after its writes (the viewer's server) calls it before it waits, so that a
    signal ends it again."""
    _Signals.holding = False
    pending, _Signals.pending = _Signals.pending, None
    if pending is not None:
        raise Interrupted(pending)


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether paths ``a`` and ``b`` name one file: equal once symlinks are resolved,
    or hard links to one inode."""
    a, b = Path(a), Path(b)
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    with contextlib.suppress(OSError):
        return os.path.samefile(a, b)
    return False


def refuse_inputs(target: str | os.PathLike[str],
                  inputs: Iterable[str | os.PathLike[str] | None]) -> None:
    """Bad input if ``target`` is one of ``inputs`` (files read by the job)."""
    for source in inputs:
        if source is not None and same_file(target, source):
            raise PaloozaError(f"{target}: output would overwrite the input "
                               f"({os.path.realpath(source)})")


def _new_file_mode(target: Path) -> int:
    """The mode ``open(target, "w")`` would leave: the existing file's, else 0666 & ~umask."""
    with contextlib.suppress(FileNotFoundError):
        return stat.S_IMODE(os.stat(target).st_mode)
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike[str],
                inputs: Iterable[str | os.PathLike[str] | None] = ()) -> Iterator[Path]:
    """Yield a temporary path to write; on success it is renamed onto ``target``.

    inputs: the files the job reads; ``target`` may not be any of them (through
    symlinks and hard links). On any exception, signals included, the temporary file is
    removed and the exception propagates.
    """
    target = Path(target)
    refuse_inputs(target, inputs)
    deliver_held()
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent
        )
    except (FileExistsError, NotADirectoryError):
        raise PaloozaError(f"{target}: {target.parent} is not a folder") from None
    except OSError as exc:
        raise PaloozaError(f"{target}: cannot write in {target.parent} "
                           f"({exc.strerror or exc})") from None
    try:
        try:
            os.fchmod(fd, _new_file_mode(target))
        finally:
            os.close(fd)
        yield Path(tmp)
        _Signals.holding = _Signals.active
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if _Signals.holding:
            deliver_held()
        raise
