"""The viewer's wire format: a JSON description plus one binary blob of little-endian
float32/int32 arrays, each named in the JSON with its offset and shape.
"""

import json

import numpy as np

_DTYPES = {
    "f": ("f4", np.dtype("<f4")),
    "i": ("i4", np.dtype("<i4")),
    "u": ("i4", np.dtype("<i4")),
    "b": ("i4", np.dtype("<i4")),
}


class ScenePackage:
    """Arrays and metadata being gathered for the browser (``scene.json`` + ``scene.bin``)."""

    def __init__(self, meta):
        self.meta = dict(meta, arrays={})
        self._chunks = []
        self._size = 0

    def add(self, name, array):
        """Store ``array`` (floats as float32, integers as int32) under ``name``; returns name."""
        array = np.asarray(array)
        tag, dtype = _DTYPES[array.dtype.kind]
        data = np.ascontiguousarray(array, dtype=dtype).tobytes()
        self.meta["arrays"][name] = {"offset": self._size, "dtype": tag, "shape": list(array.shape)}
        self._chunks.append(data)
        self._size += len(data)
        return name

    def files(self):
        """``{"scene.json": bytes, "scene.bin": bytes}``."""
        return {"scene.json": json.dumps(self.meta).encode(), "scene.bin": b"".join(self._chunks)}
