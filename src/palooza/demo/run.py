"""The demo job: build the embedded shot, roll the ball, rig the character, draw it."""

from pathlib import Path

from palooza.demo import picture, scene
from palooza.shot.rig import GuideSpec, rig_shot
from palooza.shot.roll import roll_shot
from palooza.usd import stage


def run(out_dir):
    """Run every tool on the demo shot; returns {what: path} of the files written."""
    out = Path(out_dir)
    files = {"shot": scene.build(out / "shot.usda")}
    track, orientations = roll_shot(files["shot"], scene.BALL, out / "rolled.usda")
    files["rolled"] = out / "rolled.usda"
    feet_roll = lambda frames: frames >= 60  # noqa: E731  (the feet ride the ball late on)
    guides = [GuideSpec(f"{scene.CHARACTER}/{limb}",
                        rolls=feet_roll if "Foot" in limb else None) for limb in scene.LIMBS]
    tracks = rig_shot(files["rolled"], scene.BALL, scene.CHARACTER, out / "rigged.usda", guides)
    files["rigged"] = out / "rigged.usda"
    up = stage.stage_info(stage.open_stage(files["shot"])).up
    files["picture"] = picture.render(
        out / "demo.png", track.positions, orientations, scene.BALL_RADIUS, up,
        guides=[(p.rsplit("/", 1)[-1], t.positions) for p, t in tracks.items()],
    )
    return files
