"""Where a layer came from: a content hash of its inputs, recorded in its metadata.

An output layer records, in ``customLayerData["palooza"]``, the palooza version, the
command, its options and a hash of all of them together with the bytes of every
input file (the shot and every file it names as an asset: sublayers, references,
payloads, value clips).
Running the same command on unchanged inputs gives the same hash, so a batch (or a
shell loop with ``--skip-unchanged``) can tell that an output is up to date.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from pxr import Sdf, Tf

KEY = "palooza"
PathLike = str | os.PathLike[str]
USD_SUFFIXES = (".usd", ".usda", ".usdc")


class Files:
    """What a run's hash needs of each input file, the SHA-256 of its bytes and the files
    it names as assets, each file read once. One instance serves many hashes over shared
    inputs (in a batch the shot is an input of every step of its chain) while the files
    do not change: a batch's check before anything is submitted, or one command's run."""

    def __init__(self) -> None:
        self._known: dict[Path, tuple[str, list[Path]]] = {}

    def _entry(self, path: PathLike) -> tuple[str, list[Path]]:
        path = Path(path)
        entry = self._known.get(path)
        if entry is None:
            entry = self._known[path] = _digest_and_assets(path)
        return entry

    def digest(self, path: PathLike) -> str:
        """SHA-256 of the bytes of the file ``path``."""
        return self._entry(path)[0]

    def assets(self, path: PathLike) -> list[Path]:
        """The files ``path`` names as assets (absolute, unchecked; none unless a layer)."""
        return self._entry(path)[1]


def layer_files(path: PathLike, files: Files | None = None) -> list[Path]:
    """The file ``path`` and every file it names as an asset, recursively (absolute
    paths, in the order found): sublayers, references, payloads, value-clip assets.
    Assets that do not exist as files are left out. files: a :class:`Files` to share
    (default: a new one).

    A text layer (``.usda``) is scanned for its ``@asset@`` paths, which finds all of
    them (clips too) without parsing the layer; a binary one is opened with Sdf.
    """
    files = files or Files()
    found, todo = [], [Path(path).resolve()]
    while todo:
        current = todo.pop(0)
        if current in found or not current.is_file():
            continue
        found.append(current)
        todo.extend(files.assets(current))
    return found


# @path@, and @@@path@@@ for paths holding an @ (anchored at its first @).
_ASSET = re.compile(rb"@@@(.*?)@@@|@([^@\n]+)@")


def _digest_and_assets(path: Path) -> tuple[str, list[Path]]:
    """(SHA-256 of the file's bytes, the absolute paths of the assets it names)."""
    if path.suffix.lower() not in USD_SUFFIXES:
        return file_digest(path), []
    with open(path, "rb") as f:
        text = f.read(5) == b"#usda"
    if text:
        data = path.read_bytes()
        names = [(a or b).decode("utf-8", "replace") for a, b in _ASSET.findall(data)]
        return hashlib.sha256(data).hexdigest(), _resolved(path, names)
    return file_digest(path), _resolved(path, _binary_asset_paths(path))


def _resolved(path: Path, names: list[str]) -> list[Path]:
    return [(path.parent / name).resolve() for name in names]


def _binary_asset_paths(path: Path) -> list[str]:
    # A fresh read: the layer registry may hold an older copy of an edited file. A file
    # USD cannot read names no assets; the job that opens it says what is wrong.
    try:
        layer = Sdf.Layer.OpenAsAnonymous(str(path))
    except Tf.ErrorException:
        return []
    if layer is None:
        return []
    return list(layer.GetCompositionAssetDependencies()) + \
        list(layer.GetExternalAssetDependencies())


def file_digest(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def digest(command: str, options: dict[str, Any], inputs: Iterable[PathLike], version: str,
           files: Files | None = None) -> str:
    """The hash of a run: ``command`` name, ``options`` (a JSON-able dict), the bytes of
    the ``inputs`` files (in order) and the palooza ``version``. files: a :class:`Files`
    that may already know some inputs' digests."""
    files = files or Files()
    record = {"command": command, "options": options, "version": version,
              "inputs": [files.digest(p) for p in inputs]}
    return hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()


def stamp(command: str, options: dict[str, Any], run_hash: str,
          version: str) -> dict[str, dict[str, str]]:
    """The ``customLayerData`` that records a run in its output layer."""
    return {KEY: {"version": version, "command": command, "hash": run_hash,
                  "options": json.dumps(options, sort_keys=True)}}


# The start of a text layer whose customLayerData begins with palooza's record, as USD
# writes it (keys sorted, one per line): the recorded hash without parsing the layer.
_RECORD = re.compile(rb'#usda 1\.0\n\(\n'
                     rb'    customLayerData = \{\n'
                     rb'        dictionary palooza = \{\n'
                     rb'            string command = "[^"\\\n]*"\n'
                     rb'            string hash = "([0-9a-f]{64})"\n')


def recorded_hash(path: PathLike) -> str | None:
    """The run hash recorded in the layer at ``path`` (None if none or unreadable).

    A layer written by palooza starts with the record, so it is read from the file's
    first bytes; any other start (a binary layer, other layer metadata first) is read
    by Sdf, the layer's metadata only."""
    try:
        with open(path, "rb") as f:
            head = f.read(1024)
    except OSError:
        return None
    match = _RECORD.match(head)
    if match:
        return match[1].decode()
    layer = Sdf.Layer.OpenAsAnonymous(str(path), metadataOnly=True)
    if layer is None:
        return None
    return dict(layer.customLayerData.get(KEY, {})).get("hash")
