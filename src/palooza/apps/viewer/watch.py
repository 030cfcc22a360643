"""Reloading ``palooza view``: re-export the shot when a file of its layers changes on
disk, and tell the page through ``/scene/version.json``.

The page polls that file: with ``--watch`` (``auto``) it reloads by itself, keeping its
camera and frame; otherwise its reload button says the shot changed.
"""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Self

from palooza.apps.viewer.server import ViewerServer
from palooza.errors import PaloozaError
from palooza.usd.stage import layer_files, open_stage

Stamps = dict[str, tuple[int, int] | None]


def version_file(version: int, auto: bool) -> bytes:
    """The bytes of ``/scene/version.json``."""
    return json.dumps({"version": version, "auto": bool(auto)}).encode()


def _stamps(paths: Iterable[str]) -> Stamps:
    out: Stamps = {}
    for p in paths:
        try:
            s = Path(p).stat()
            out[p] = (s.st_mtime_ns, s.st_size)
        except OSError:
            out[p] = None
    return out


class ShotWatcher:
    """Poll the layer files of ``shot`` every ``interval`` seconds; when one changes,
    ``export()`` (-> {name: bytes}) runs again and the result goes to
    ``server.replace_scene`` with a new version. An export that fails (a half-saved
    file) keeps the last good scene and is retried at the next change."""

    def __init__(self, shot: str | os.PathLike[str], export: Callable[[], Mapping[str, bytes]],
                 server: ViewerServer, auto: bool = False, interval: float = 1.0,
                 report: Callable[[str], object] | None = None) -> None:
        self.shot, self.export, self.server = shot, export, server
        self.auto, self.interval, self.report = auto, interval, report
        self.version = 0
        self._stop = threading.Event()
        self._seen = _stamps(layer_files(open_stage(shot)))
        self._thread: threading.Thread | None = None

    def scene(self, files: Mapping[str, bytes]) -> dict[str, bytes]:
        """``files`` with this watcher's version.json added."""
        return dict(files, **{"version.json": version_file(self.version, self.auto)})

    def check(self) -> bool:
        """Re-export if a layer file changed since the last look; returns whether it did."""
        now = _stamps(self._seen)
        if now == self._seen:
            return False
        self._seen = now
        try:
            files = self.export()
            self._seen = _stamps(layer_files(open_stage(self.shot)))
        except PaloozaError as exc:
            if self.report:
                self.report(f"not reloaded: {exc}")
            return False
        self.version += 1
        self.server.replace_scene(self.scene(files))
        if self.report:
            self.report(f"reloaded {self.shot} (version {self.version})")
        return True

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            self.check()

    def start(self) -> Self:
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
