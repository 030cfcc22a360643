"""Where a layer came from: a content hash of its inputs, recorded in its metadata.

An output layer records, in ``customLayerData["palooza"]``, the palooza version, the
command, its options and a hash of all of them together with the bytes of every
input file (the shot and every layer it composes: sublayers, references, payloads).
Running the same command on unchanged inputs gives the same hash, so a batch (or a
shell loop with ``--skip-unchanged``) can tell that an output is up to date.
"""

import hashlib
import json
import os
from pathlib import Path

from pxr import Sdf

KEY = "palooza"


def layer_files(path):
    """The file ``path`` and every layer file it composes, recursively (absolute paths,
    in the order found). Dependencies that do not exist are left out."""
    found, todo = [], [Path(path).resolve()]
    while todo:
        current = todo.pop(0)
        if current in found or not current.is_file():
            continue
        found.append(current)
        if current.suffix.lower() not in (".usd", ".usda", ".usdc"):
            continue
        # A fresh read: the layer registry may hold an older copy of an edited file.
        layer = Sdf.Layer.OpenAsAnonymous(str(current))
        if layer is None:
            continue
        for dep in layer.GetCompositionAssetDependencies():
            todo.append((current.parent / dep).resolve())
    return found


def file_digest(path):
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def digest(command, options, inputs, version):
    """The hash of a run: ``command`` name, ``options`` (a JSON-able dict), the bytes of
    the ``inputs`` files (in order) and the palooza ``version``."""
    record = {"command": command, "options": options, "version": version,
              "inputs": [file_digest(p) for p in inputs]}
    return hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()


def stamp(command, options, run_hash, version):
    """The ``customLayerData`` that records a run in its output layer."""
    return {KEY: {"version": version, "command": command, "hash": run_hash,
                  "options": json.dumps(options, sort_keys=True)}}


def recorded_hash(path):
    """The run hash recorded in the layer at ``path`` (None if none or unreadable)."""
    if not os.path.isfile(path):
        return None
    layer = Sdf.Layer.OpenAsAnonymous(str(path), metadataOnly=True)
    if layer is None:
        return None
    return dict(layer.customLayerData.get(KEY, {})).get("hash")
