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


def layer_files(path: str | os.PathLike[str]) -> list[Path]:
    """The file ``path`` and every file it names as an asset, recursively (absolute
    paths, in the order found): sublayers, references, payloads, value-clip assets.
    Assets that do not exist as files are left out.

    A text layer (``.usda``) is scanned for its ``@asset@`` paths, which finds all of
    them (clips too) without parsing the layer; a binary one is opened with Sdf.
    """
    found: list[Path] = []
    todo = [Path(path).resolve()]
    while todo:
        current = todo.pop(0)
        if current in found or not current.is_file():
            continue
        found.append(current)
        todo.extend((current.parent / dep).resolve() for dep in _asset_paths(current))
    return found


# @path@, and @@@path@@@ for paths holding an @ (anchored at its first @).
_ASSET = re.compile(rb"@@@(.*?)@@@|@([^@\n]+)@")


def _asset_paths(path: Path) -> list[str]:
    if path.suffix.lower() not in (".usd", ".usda", ".usdc"):
        return []
    data = path.read_bytes()
    if data.startswith(b"#usda"):
        return [(a or b).decode("utf-8", "replace") for a, b in _ASSET.findall(data)]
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


def digest(command: str, options: dict[str, Any], inputs: Iterable[str | os.PathLike[str]],
           version: str) -> str:
    """The hash of a run: ``command`` name, ``options`` (a JSON-able dict), the bytes of
    the ``inputs`` files (in order) and the palooza ``version``."""
    record = {"command": command, "options": options, "version": version,
              "inputs": [file_digest(p) for p in inputs]}
    return hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()


def stamp(command: str, options: dict[str, Any], run_hash: str,
          version: str) -> dict[str, dict[str, str]]:
    """The ``customLayerData`` that records a run in its output layer."""
    return {KEY: {"version": version, "command": command, "hash": run_hash,
                  "options": json.dumps(options, sort_keys=True)}}


def recorded_hash(path: str | os.PathLike[str]) -> str | None:
    """The run hash recorded in the layer at ``path`` (None if none or unreadable)."""
    if not os.path.isfile(path):
        return None
    layer = Sdf.Layer.OpenAsAnonymous(str(path), metadataOnly=True)
    if layer is None:
        return None
    return dict(layer.customLayerData.get(KEY, {})).get("hash")
