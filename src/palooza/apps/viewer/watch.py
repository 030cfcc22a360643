"""Reloading ``palooza view``: re-export the shot when a file of its layers changes on
disk, and tell the page through ``/scene/version.json``.

The page polls that file: with ``--watch`` (``auto``) it reloads by itself, keeping its
camera and frame; otherwise its reload button says the shot changed.
"""

import json
import threading
from pathlib import Path

from palooza.errors import PaloozaError
from palooza.usd.stage import layer_files, open_stage


def version_file(version, auto):
    """The bytes of ``/scene/version.json``."""
    return json.dumps({"version": version, "auto": bool(auto)}).encode()


def _stamps(paths):
    out = {}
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

    def __init__(self, shot, export, server, auto=False, interval=1.0, report=None):
        self.shot, self.export, self.server = shot, export, server
        self.auto, self.interval, self.report = auto, interval, report
        self.version = 0
        self._stop = threading.Event()
        self._seen = _stamps(layer_files(open_stage(shot)))
        self._thread = None

    def scene(self, files):
        """``files`` with this watcher's version.json added."""
        return dict(files, **{"version.json": version_file(self.version, self.auto)})

    def check(self):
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

    def _run(self):
        while not self._stop.wait(self.interval):
            self.check()

    def start(self):
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
