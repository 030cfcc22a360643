"""Stage-form jobs, as DCC applications and pipeline scripts call them: each takes an open
``Usd.Stage`` and authors only into its edit target; the path forms give the same result."""

import numpy as np
import pytest
from conftest import squeezed_limb
from pxr import Sdf, Usd, UsdGeom, Vt

from palooza import shot
from palooza.apps.demo import scene as demo
from palooza.usd import stage as usd_stage

LEFT_FOOT = f"{demo.CHARACTER}/LeftFoot"

GUIDES = [shot.GuideSpec(LEFT_FOOT)]
# Each job on the demo shot: its stage form, its path form and the prim whose world
# transform it animates.
JOBS = {
    "roll": (lambda s: shot.roll_stage(s, demo.BALL),
             lambda src, out: shot.roll_shot(src, demo.BALL, out), demo.BALL),
    "orient": (lambda s: shot.orient_stage(s, demo.CHARACTER, ball=demo.BALL, smoothing=2.0),
               lambda src, out: shot.orient_shot(src, demo.CHARACTER, out, ball=demo.BALL,
                                                 smoothing=2.0), demo.CHARACTER),
    "rig": (lambda s: shot.rig_stage(s, demo.BALL, demo.CHARACTER, GUIDES),
            lambda src, out: shot.rig_shot(src, demo.BALL, demo.CHARACTER, out, GUIDES),
            LEFT_FOOT),
    "retime": (lambda s: shot.retime_stage(s, demo.BALL, 1.0, 8, ease=2.0),
               lambda src, out: shot.retime_shot(src, demo.BALL, out, 1.0, 8, ease=2.0),
               demo.BALL),
    "contact": (lambda s: shot.contact_stage(s, demo.GROUND, ball_path=demo.BALL),
                lambda src, out: shot.contact_shot(src, demo.GROUND, out, ball_path=demo.BALL),
                demo.BALL),
}


@pytest.fixture(scope="module")
def demo_shot(tmp_path_factory):
    return demo.build(tmp_path_factory.mktemp("demo") / "shot.usda")


def world(stage, path):
    frames = np.arange(float(demo.FIRST), float(demo.LAST) + 1.0)
    return usd_stage.world_matrices(stage.GetPrimAtPath(path), frames)


@pytest.mark.parametrize("name", sorted(JOBS))
def test_a_stage_form_on_the_session_layer_leaves_the_root_layer_and_file_untouched(
        demo_shot, name):
    stage_form, _, animated = JOBS[name]
    before_file = demo_shot.read_bytes()
    stage = Usd.Stage.Open(str(demo_shot))
    before_root = stage.GetRootLayer().ExportToString()
    untouched = world(stage, animated)
    stage.SetEditTarget(Usd.EditTarget(stage.GetSessionLayer()))
    stage_form(stage)
    assert stage.GetRootLayer().ExportToString() == before_root
    assert not stage.GetRootLayer().dirty
    assert stage.GetSessionLayer().rootPrims, "the session layer holds the job's opinions"
    assert not np.array_equal(world(stage, animated), untouched)
    assert demo_shot.read_bytes() == before_file


@pytest.mark.parametrize("name", sorted(JOBS))
def test_the_path_form_writes_what_the_stage_form_authors(demo_shot, tmp_path, name):
    stage_form, path_form, animated = JOBS[name]
    out = tmp_path / f"{name}.usda"
    path_form(demo_shot, out)
    stage = Usd.Stage.Open(str(demo_shot))
    stage.SetEditTarget(Usd.EditTarget(stage.GetSessionLayer()))
    stage_form(stage)
    np.testing.assert_array_equal(world(Usd.Stage.Open(str(out)), animated),
                                  world(stage, animated))


def test_a_stage_form_on_an_anonymous_sublayer_of_the_session_authors_only_there(demo_shot):
    stage = Usd.Stage.Open(str(demo_shot))
    before_root = stage.GetRootLayer().ExportToString()
    scratch = Sdf.Layer.CreateAnonymous("palooza-scratch")
    stage.GetSessionLayer().subLayerPaths.append(scratch.identifier)
    stage.SetEditTarget(Usd.EditTarget(scratch))
    shot.roll_stage(stage, demo.BALL)
    orient = scratch.GetAttributeAtPath(f"{demo.BALL}.xformOp:orient:palooza")
    assert orient is not None and len(orient.GetInfo("timeSamples")) == demo.LAST - demo.FIRST + 1
    assert stage.GetRootLayer().ExportToString() == before_root
    assert not stage.GetSessionLayer().rootPrims


def test_cycle_names_its_asset_relative_to_the_layer_it_authors_into(demo_shot, tmp_path):
    from palooza.usd.walkcycle import write_walk_cycle

    asset = write_walk_cycle(tmp_path / "assets" / "walk.usda", stride=1.0, cycle_length=8)
    target = Sdf.Layer.CreateNew(str(tmp_path / "layers" / "cycle.usda"))
    target.subLayerPaths.append(str(demo_shot))
    stage = Usd.Stage.Open(target)
    shot.cycle_stage(stage, demo.BALL, 1.0, 8, asset=asset)
    clips = Usd.ClipsAPI(stage.GetPrimAtPath(f"{demo.BALL}/Cycle"))
    assert [p.path for p in clips.GetClipAssetPaths()] == ["../assets/walk.usda"]
    anonymous = Usd.Stage.Open(str(demo_shot))
    anonymous.SetEditTarget(Usd.EditTarget(anonymous.GetSessionLayer()))
    shot.cycle_stage(anonymous, demo.BALL, 1.0, 8, asset=asset)
    clips = Usd.ClipsAPI(anonymous.GetPrimAtPath(f"{demo.BALL}/Cycle"))
    assert [p.path for p in clips.GetClipAssetPaths()] == [asset.resolve().as_posix()]


def test_dent_stage_authors_pulled_points_into_the_edit_target_only(tmp_path):
    _, dented, faces, region = squeezed_limb(nu=24, nv=36)
    path = tmp_path / "limb.usda"
    stage = Usd.Stage.CreateNew(str(path))
    mesh = UsdGeom.Mesh.Define(stage, "/Limb")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(dented.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr([len(f) for f in faces])
    mesh.CreateFaceVertexIndicesAttr(np.concatenate(faces).tolist())
    UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
        "palooza:dentMask", Sdf.ValueTypeNames.FloatArray, UsdGeom.Tokens.vertex
    ).Set(region.astype(np.float32).tolist())
    stage.GetRootLayer().Save()
    before = path.read_bytes()
    live = Usd.Stage.Open(str(path))
    live.SetEditTarget(Usd.EditTarget(live.GetSessionLayer()))
    done = shot.dent_stage(live, "primvars:palooza:dentMask")
    assert (done.vertices, done.frames) == (len(dented), 1)
    assert done.region == int(region.sum())
    pulled = np.asarray(UsdGeom.Mesh(live.GetPrimAtPath("/Limb")).GetPointsAttr().Get())
    assert np.abs(pulled - dented.astype(np.float32)).max() > 1e-3
    assert not live.GetRootLayer().dirty and path.read_bytes() == before
    written = tmp_path / "fixed.usda"
    shot.dent_shot(path, written, "primvars:palooza:dentMask")
    reopened = Usd.Stage.Open(str(written))
    points = UsdGeom.Mesh(reopened.GetPrimAtPath("/Limb")).GetPointsAttr().Get()
    np.testing.assert_array_equal(np.asarray(points), pulled)
