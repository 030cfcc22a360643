"""Write fuzz/corpus/ from the files the test suite builds (re-run when they change).

    PYTHONPATH=src:tests python fuzz/seed.py
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from conftest import write_ball_shot
from test_dent_cli import write_obj, write_ply
from test_reliability_cli import _ply, dented_grid

CORPUS = Path(__file__).parent / "corpus"


def seeds():
    """{target: {name: bytes}} of small valid and nearly valid inputs."""
    V, quads = dented_grid(3)
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        write_obj(tmp / "m.obj", V, tris)
        for binary in (False, True):
            write_ply(tmp / f"m{int(binary)}.ply", V, tris, binary)
        _ply(tmp / "quads.ply", V, quads)
        write_ball_shot(tmp / "ball.usda", frames=range(1, 5))
        files = {p.name: p.read_bytes() for p in tmp.iterdir()}
    ground = "\n".join([
        '#usda 1.0', '(', '    upAxis = "Y"', ')', 'def Mesh "Ground"', '{',
        '    int[] faceVertexCounts = [4, 4]',
        '    int[] faceVertexIndices = [0, 1, 4, 3, 1, 2, 5, 4]',
        '    point3f[] points = [(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 0, 1), (1, 0.5, 1), '
        '(2, 0, 1)]',
        '    double3 xformOp:scale = (1, 1, 1)', '    uniform token[] xformOpOrder = '
        '["xformOp:scale"]', '}', ''])
    host = "Host: 127.0.0.1:9\r\n"
    return {
        "obj": {"grid.obj": files["m.obj"]},
        "ply": {"ascii.ply": files["m0.ply"], "binary.ply": files["m1.ply"],
                "quads.ply": files["quads.ply"]},
        "region": {"indices.txt": b"\x10" + b"# dent\n1\n2, 3\n",
                   "weights.txt": b"\x10" + b"4 0.5\n5 1\n"},
        "usda": {"ball.usda": files["ball.usda"], "ground.usda": ground.encode()},
        "request": {"page": f"GET / HTTP/1.1\r\n{host}\r\n".encode(),
                    "head": f"HEAD /scene/scene.json HTTP/1.0\r\n{host}\r\n".encode(),
                    "foreign": b"GET / HTTP/1.1\r\nHost: evil.example\r\n\r\n",
                    "post": f"POST / HTTP/1.1\r\n{host}Content-Length: 3\r\n\r\nabc".encode()},
    }


def main():
    for target, files in seeds().items():
        folder = CORPUS / target
        folder.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            (folder / name).write_bytes(data)
    print(f"wrote {sum(map(len, seeds().values()))} seeds under {CORPUS}", file=sys.stderr)


if __name__ == "__main__":
    main()
