"""Fuzz targets: every reader of user files, fed arbitrary bytes.

Each target takes one input and must either accept it or raise PaloozaError (bad
input, one line); any other exception, a hang or a crash is a defect. The targets are
plain functions so the suite can replay the corpus and every crash found through them
(tests/test_fuzz.py); fuzz/run.py drives them with atheris (coverage-guided).
"""

import socket
import tempfile
from pathlib import Path

from palooza import limits
from palooza.apps.viewer.server import _content_type, _handler
from palooza.errors import PaloozaError
from palooza.io import meshio
from palooza.usd import layer, mesh, stage, track

_TMP = Path(tempfile.mkdtemp(prefix="palooza-fuzz-"))


def _file(data, suffix):
    path = _TMP / f"input{suffix}"
    path.write_bytes(data)
    return path


# An input may ask for any amount of work; past this budget it must be refused.
BUDGET = 256 << 20


def _bad_input_only(read):
    """Run ``read()``; PaloozaError is the one accepted way to refuse."""
    limits.set_budget(BUDGET)
    try:
        read()
    except PaloozaError as exc:
        assert "\n" not in str(exc), f"multi-line error: {exc!r}"
    finally:
        limits.set_budget(None)


def obj(data):
    _bad_input_only(lambda: meshio.read_mesh(_file(data, ".obj")))


def ply(data):
    _bad_input_only(lambda: meshio.read_mesh(_file(data, ".ply")))


def region(data):
    # The vertex count comes from the input too, so out-of-range indices are reached.
    n = 1 + (data[0] if data else 0)
    _bad_input_only(lambda: meshio.read_region(_file(data[1:], ".txt"), n))


def _read_shot(path):
    shot = stage.open_stage(path)
    layer.input_files(path)
    for prim in shot.Traverse():
        where = str(prim.GetPath())
        if prim.GetTypeName() == "Mesh":
            mesh.polygons(prim)
            mesh.point_samples(prim)
            mesh.subdiv_mesh(prim).patch_table()
        elif prim.GetTypeName() == "Sphere":
            track.read_ball(shot, where)
        elif stage.transform_times(prim):
            track.read_track(shot, where)


def usda(data):
    _bad_input_only(lambda: _read_shot(_file(data, ".usda")))


ROUTES = {"/": (b"page", _content_type("/")),
          "/scene/scene.json": (b"{}", _content_type("/scene/scene.json"))}
HANDLER = _handler(ROUTES, lambda: {"127.0.0.1:9", "localhost:9"}, 0.2)


def request(data):
    """One raw HTTP request through the viewer's handler, over a real socket pair."""
    server_end, client_end = socket.socketpair()
    with server_end, client_end:
        client_end.sendall(data[:60_000])
        client_end.shutdown(socket.SHUT_WR)
        HANDLER(server_end, ("127.0.0.1", 9), None)
        server_end.shutdown(socket.SHUT_WR)
        client_end.settimeout(2)
        reply = b"".join(iter(lambda: client_end.recv(65536), b""))
    assert reply == b"" or reply.startswith(b"HTTP/1."), reply[:80]


TARGETS = {"obj": obj, "ply": ply, "region": region, "usda": usda, "request": request}
NAMES = sorted(TARGETS)


def every(data):
    """All targets in one: the first byte picks the reader (``NAMES``), the rest is
    its input; what the suite's single short run fuzzes."""
    if data:
        TARGETS[NAMES[data[0] % len(NAMES)]](data[1:])


def tagged(name, data):
    """``data`` for ``name`` as an input of :func:`every`."""
    return bytes([NAMES.index(name)]) + data


TARGETS["every"] = every
CORPUS = Path(__file__).parent / "corpus"
CRASHES = Path(__file__).parent / "crashes"
