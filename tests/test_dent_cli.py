"""``palooza dent`` on OBJ, PLY and animated USD files: outputs, coherence, bad input."""

import numpy as np
import pytest
from conftest import squeezed_limb
from dent_cases import plane_trough
from pxr import Sdf, Usd, UsdGeom, Vt

from palooza.apps.cli import main
from palooza.dent import pull
from palooza.io.meshio import read_mesh


@pytest.fixture(scope="module")
def case():
    return plane_trough(scale=0.3)


def run(argv):
    """Run the CLI; returns the exit status (0 on success)."""
    try:
        main(argv)
    except SystemExit as exc:
        return exc.code
    return 0


def write_obj(path, V, F, extra="vt 0 0\n"):
    lines = ["# a dented plane", "o body"] + [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in V]
    lines += [extra.strip()] + [f"f {a + 1}/1 {b + 1}/1 {c + 1}/1" for a, b, c in F]
    path.write_text("\n".join(lines) + "\n")


def write_ply(path, V, F, binary):
    conf = np.arange(len(V), dtype=np.float32)
    head = ["ply", f"format {'binary_little_endian' if binary else 'ascii'} 1.0",
            f"element vertex {len(V)}", "property float confidence", "property double x",
            "property double y", "property double z", f"element face {len(F)}",
            "property list uchar int vertex_indices", "end_header"]
    body = b""
    if binary:
        rows = np.zeros(len(V), dtype=[("c", "<f4"), ("x", "<f8"), ("y", "<f8"), ("z", "<f8")])
        rows["c"], rows["x"], rows["y"], rows["z"] = conf, V[:, 0], V[:, 1], V[:, 2]
        faces = np.zeros(len(F), dtype=[("k", "u1"), ("i", "<i4", 3)])
        faces["k"], faces["i"] = 3, F
        body = rows.tobytes() + faces.tobytes()
    else:
        text = [f"{c} {x!r} {y!r} {z!r}" for c, (x, y, z) in zip(conf, V.tolist(), strict=True)]
        text += [f"3 {a} {b} {c}" for a, b, c in F]
        body = ("\n".join(text) + "\n").encode()
    path.write_bytes(("\n".join(head) + "\n").encode() + body)


def region_file(path, case, weights=None):
    idx = np.flatnonzero(case.region)
    if weights is None:
        path.write_text("# dent\n" + "\n".join(map(str, idx)) + "\n")
    else:
        path.write_text("\n".join(f"{i} {w}" for i, w in zip(idx, weights, strict=True)))
    return path


def test_obj_output_is_the_input_with_only_positions_changed(tmp_path, case):
    src, out = tmp_path / "body.obj", tmp_path / "out.obj"
    write_obj(src, case.dented, case.F)
    before = src.read_bytes()
    assert run(["dent", str(src), "-o", str(out), "--region",
                str(region_file(tmp_path / "r.txt", case))]) == 0
    assert src.read_bytes() == before
    got = read_mesh(out)
    np.testing.assert_allclose(got.V, pull(case.dented, case.F, case.region), atol=1e-12)
    keep = lambda p: [x for x in p.read_text().splitlines() if not x.startswith("v ")]  # noqa: E731
    assert keep(out) == keep(src)


@pytest.mark.parametrize("method", ["deltamush", "fair"])
def test_a_rest_pose_file_reaches_the_rest_methods(tmp_path, case, method):
    src, rest, out = tmp_path / "body.obj", tmp_path / "rest.obj", tmp_path / "out.obj"
    write_obj(src, case.dented, case.F)
    write_obj(rest, case.truth, case.F)
    assert run(["dent", str(src), "-o", str(out), "--method", method, "--rest", str(rest),
                "--region", str(region_file(tmp_path / "r.txt", case))]) == 0
    np.testing.assert_allclose(read_mesh(out).V, pull(case.dented, case.F, case.region,
                                                      method=method, rest=case.truth), atol=1e-12)


def test_deltamush_without_a_rest_pose_is_a_one_line_error(tmp_path, case, capsys):
    src = tmp_path / "body.obj"
    write_obj(src, case.dented, case.F)
    assert run(["dent", str(src), "-o", str(tmp_path / "out.obj"), "--method", "deltamush",
                "--region", str(region_file(tmp_path / "r.txt", case))]) == 2
    assert "rest" in capsys.readouterr().err and not (tmp_path / "out.obj").exists()


def test_soft_weights_from_an_index_weight_file(tmp_path, case):
    src, out = tmp_path / "body.obj", tmp_path / "out.obj"
    write_obj(src, case.dented, case.F)
    w = np.full(case.region.sum(), 0.5)
    assert run(["dent", str(src), "-o", str(out), "--region",
                str(region_file(tmp_path / "r.txt", case, w))]) == 0
    full = pull(case.dented, case.F, case.region)
    np.testing.assert_allclose(read_mesh(out).V - case.dented, 0.5 * (full - case.dented),
                               atol=1e-12)


@pytest.mark.parametrize("binary", [False, True], ids=["ascii", "binary"])
def test_ply_keeps_faces_and_extra_properties(tmp_path, case, binary):
    src, out = tmp_path / "body.ply", tmp_path / "out.ply"
    write_ply(src, case.dented, case.F, binary)
    assert run(["dent", str(src), "-o", str(out), "--region",
                str(region_file(tmp_path / "r.txt", case))]) == 0
    a, b = read_mesh(src), read_mesh(out)
    assert a.faces == b.faces
    np.testing.assert_allclose(b.V, pull(case.dented, case.F, case.region), atol=1e-12)
    if binary:
        np.testing.assert_array_equal(b._layout["table"]["confidence"],
                                      a._layout["table"]["confidence"])
        assert b._layout["rest"] == a._layout["rest"]
    else:
        first_column = [r.split()[0] for r in b._layout["rows"]]
        assert first_column == [r.split()[0] for r in a._layout["rows"]]


def write_shot(path, F, frames, region):
    """A USD mesh /World/body with ``frames`` of points on time codes 1, 2, ... and the
    ``region`` as a dentMask primvar; returns the points as USD stores them."""
    shot = Usd.Stage.CreateNew(str(path))
    shot.SetStartTimeCode(1)
    shot.SetEndTimeCode(len(frames))
    mesh = UsdGeom.Mesh.Define(shot, "/World/body")
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([F.shape[1]] * len(F)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(F.ravel().tolist()))
    for t, P in enumerate(frames, start=1):
        mesh.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(P.astype(np.float32)), t)
    mask = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
        "palooza:dentMask", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex)
    mask.Set(Vt.FloatArray(region.astype(float).tolist()))
    shot.Save()
    return [P.astype(np.float32).astype(np.float64) for P in frames]


def animated_shot(path, case, frames):
    """A USD mesh whose dent deepens while the sheet bends, with a dentMask primvar."""
    dent = case.dented - case.truth
    x, y = case.truth[:, 0], case.truth[:, 1]
    points = [case.truth + np.c_[np.zeros_like(x), 0.005 * t * np.sin(x),
                                 0.01 * t * (x ** 2 - 0.5 * y)] + (1.0 + 0.5 * t) * dent
              for t in range(1, frames + 1)]
    return write_shot(path, case.F, points, case.region)


def shot_result(path, frames):
    """The points ``palooza dent`` wrote on each of ``frames`` time codes."""
    result_stage = Usd.Stage.Open(str(path))  # held: its prims die with it
    attr = UsdGeom.Mesh(result_stage.GetPrimAtPath("/World/body")).GetPointsAttr()
    return [np.asarray(attr.Get(t), dtype=np.float64) for t in range(1, frames + 1)]


def test_usd_shot_gets_a_layer_over_the_input_with_every_frame(tmp_path, case):
    src, out = tmp_path / "shot.usda", tmp_path / "fixed.usda"
    points = animated_shot(src, case, 4)
    before = src.read_bytes()
    assert run(["dent", str(src), "-o", str(out), "--region", "primvars:palooza:dentMask"]) == 0
    assert src.read_bytes() == before
    layer = Sdf.Layer.FindOrOpen(str(out))
    assert list(layer.subLayerPaths) == ["shot.usda"]
    result_stage = Usd.Stage.Open(str(out))
    attr = UsdGeom.Mesh(result_stage.GetPrimAtPath("/World/body")).GetPointsAttr()
    assert attr.GetTimeSamples() == [1.0, 2.0, 3.0, 4.0]
    first = np.asarray(attr.Get(1), dtype=np.float64)
    np.testing.assert_allclose(first, pull(points[0], case.F, case.region), atol=1e-6)
    last = np.asarray(attr.Get(4), dtype=np.float64)
    np.testing.assert_array_equal(last[~case.region], points[3][~case.region].astype(np.float32))


def test_shot_result_changes_no_more_than_its_surroundings_between_frames(tmp_path, case):
    src, out = tmp_path / "shot.usda", tmp_path / "fixed.usda"
    points = animated_shot(src, case, 6)
    assert run(["dent", str(src), "-o", str(out), "--region", "primvars:palooza:dentMask"]) == 0
    result = shot_result(out, 6)
    outside = ~case.region
    for t in range(1, 6):
        change = np.linalg.norm(result[t] - result[t - 1], axis=1)
        surroundings = np.linalg.norm(points[t] - points[t - 1], axis=1)[outside].max()
        # The dent deepens every frame inside the region; the result must not follow it.
        inside = np.linalg.norm(points[t] - points[t - 1], axis=1)[case.region].max()
        assert change.max() <= 1.5 * surroundings < inside


def test_a_squeezed_limb_shot_is_made_round_and_does_not_pop(tmp_path):
    # A band around a limb (the loft base): the limb sways and its squeeze deepens.
    truth, dented, F, region = squeezed_limb()
    frames = [truth + [0.0, 0.02 * t, 0.0] * np.sin(truth) + (1.0 + 0.25 * t) * (dented - truth)
              for t in range(4)]
    src, out = tmp_path / "limb.usda", tmp_path / "fixed.usda"
    points = write_shot(src, F, frames, region)
    assert run(["dent", str(src), "-o", str(out), "--region", "primvars:palooza:dentMask"]) == 0
    result = shot_result(out, 4)
    np.testing.assert_allclose(result[0], pull(points[0], F, region), atol=1e-6)
    squeeze = np.linalg.norm(dented - truth, axis=1).max()  # frames[0] is the dented limb
    assert np.linalg.norm(result[0] - truth, axis=1).max() < 0.05 * squeeze
    for t in range(1, 4):
        change = np.linalg.norm(result[t] - result[t - 1], axis=1).max()
        step = np.linalg.norm(points[t] - points[t - 1], axis=1)
        assert change <= 1.5 * step[~region].max() < step[region].max()


def test_geodesic_method_runs_on_a_static_usd_mesh(tmp_path, case):
    src, out = tmp_path / "still.usda", tmp_path / "fixed.usda"
    shot = Usd.Stage.CreateNew(str(src))
    mesh = UsdGeom.Mesh.Define(shot, "/body")
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * len(case.F)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(case.F.ravel().tolist()))
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(case.dented.astype(np.float32)))
    shot.Save()
    region = region_file(tmp_path / "r.txt", case)
    assert run(["dent", str(src), "-o", str(out), "--region", str(region), "--method",
                "geodesic", "--iterations", "5"]) == 0
    result_stage = Usd.Stage.Open(str(out))
    got = np.asarray(UsdGeom.Mesh(result_stage.GetPrimAtPath("/body")).GetPointsAttr().Get())
    assert np.abs(got[:, 2]).max() < np.abs(case.dented[:, 2]).max()


def bad_files(tmp_path, case):
    src = tmp_path / "body.obj"
    write_obj(src, case.dented, case.F)
    nan = tmp_path / "nan.obj"
    V = case.dented.copy()
    V[3] = np.nan
    write_obj(nan, V, case.F)
    good = region_file(tmp_path / "r.txt", case)
    far = tmp_path / "far.txt"
    far.write_text(f"1\n{len(V) + 10}\n")
    empty = tmp_path / "empty.txt"
    empty.write_text("# nothing painted\n")
    return {
        "nan": ([str(nan), "--region", str(good)], "NaN"),
        "out of range": ([str(src), "--region", str(far)], "out of range"),
        "empty region": ([str(src), "--region", str(empty)], "region is empty"),
        "no region file": ([str(src), "--region", "primvars:mask"], "no such region file"),
        "missing input": ([str(tmp_path / "none.obj"), "--region", str(good)], "no such file"),
    }


@pytest.mark.parametrize("name", ["nan", "out of range", "empty region", "no region file",
                                  "missing input"])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, case, capsys, name):
    args, message = bad_files(tmp_path, case)[name]
    listing = sorted(p.name for p in tmp_path.iterdir())
    assert run(["dent", args[0], "-o", str(tmp_path / "out.obj")] + args[1:]) == 2
    err = capsys.readouterr().err
    assert message in err.replace("\n", " ")
    assert sorted(p.name for p in tmp_path.iterdir()) == listing


def test_usd_without_the_primvar_is_a_clear_error(tmp_path, case, capsys):
    src = tmp_path / "shot.usda"
    animated_shot(src, case, 2)
    assert run(["dent", str(src), "-o", str(tmp_path / "out.usda"), "--region",
                "primvars:palooza:otherMask"]) == 2
    assert "found 0 meshes with primvar" in capsys.readouterr().err.replace("\n", " ")
    assert not (tmp_path / "out.usda").exists()
