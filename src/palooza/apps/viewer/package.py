"""The viewer's wire format: a JSON description plus one binary blob of little-endian
float32/int32 arrays, each named in the JSON with its offset and shape; every key and
array is one that :mod:`palooza.apps.viewer.schema` declares.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from palooza.apps.viewer.schema import check_array, check_scene


class ScenePackage:
    """Arrays and metadata being gathered for the browser (``scene.json`` + ``scene.bin``)."""

    def __init__(self, meta: Mapping[str, Any]) -> None:
        self.meta: dict[str, Any] = dict(meta, arrays={})
        self._chunks: list[bytes] = []
        self._size = 0

    def add(self, name: str, array: ArrayLike) -> str:
        """Store ``array`` under ``name`` with the dtype the schema declares for it (floats
        as float32, integers as int32); returns name. Raises SchemaError for an undeclared
        name or an array of the wrong kind, rank or fixed size."""
        array = np.asarray(array)
        tag = check_array(name, array).dtype
        data = np.ascontiguousarray(array, dtype=np.dtype(tag).newbyteorder("<")).tobytes()
        self.meta["arrays"][name] = {"offset": self._size, "dtype": tag, "shape": list(array.shape)}
        self._chunks.append(data)
        self._size += len(data)
        return name

    def files(self) -> dict[str, bytes]:
        """``{"scene.json": bytes, "scene.bin": bytes}``, once the whole scene is checked
        against the schema."""
        check_scene(self.meta, self._size)
        return {"scene.json": json.dumps(self.meta).encode(), "scene.bin": b"".join(self._chunks)}
