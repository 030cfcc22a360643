"""The demo job: build the embedded shot, roll the ball, aim and rig the character, link
its walk cycle, draw it (a plot of the path and a contact sheet of the shot)."""

import os
from pathlib import Path
from typing import Any

from palooza.apps.demo import picture, scene
from palooza.apps.render import render_sheet
from palooza.shot.cycle import cycle_shot
from palooza.shot.orient import orient_shot
from palooza.shot.rig import GuideSpec, rig_shot
from palooza.shot.roll import roll_shot
from palooza.usd import stage
from palooza.usd.walkcycle import write_walk_cycle

# A scurrying hamster-ball walk: one stride per ball diameter, planted at the stand-in's
# foot height below the character's root.
WALK: dict[str, Any] = {"stride": 2 * scene.BALL_RADIUS, "cycle_length": 8}


def run(out_dir: str | os.PathLike) -> dict[str, Path]:
    """Run every tool on the demo shot; returns {what: path} of the files written."""
    out = Path(out_dir)
    files = {"shot": scene.build(out / "shot.usda")}
    track, orientations = roll_shot(files["shot"], scene.BALL, out / "rolled.usda")
    files["rolled"] = out / "rolled.usda"
    # The ball's keys are linear, with corners every 8 frames: smoothing rounds the turns.
    orient_shot(files["rolled"], scene.CHARACTER, out / "oriented.usda", ball=scene.BALL,
                smoothing=2.0)
    files["oriented"] = out / "oriented.usda"
    feet_roll = lambda frames: frames >= 60  # noqa: E731  (the feet ride the ball late on)
    guides = [GuideSpec(f"{scene.CHARACTER}/{limb}",
                        rolls=feet_roll if "Foot" in limb else None) for limb in scene.LIMBS]
    tracks = rig_shot(files["oriented"], scene.BALL, scene.CHARACTER, out / "rigged.usda", guides)
    files["rigged"] = out / "rigged.usda"
    files["cycle"] = write_walk_cycle(out / "walk.usda", **WALK, ground=-0.35)
    cycle_shot(files["rigged"], scene.CHARACTER, out / "walking.usda", **WALK,
               asset=files["cycle"])
    files["walking"] = out / "walking.usda"
    up = stage.stage_info(stage.open_stage(files["shot"])).up
    files["picture"] = picture.render(
        out / "demo.png", track.positions, orientations, scene.BALL_RADIUS, up,
        guides=[(p.rsplit("/", 1)[-1], t.positions) for p, t in tracks.items()],
    )
    files["sheet"] = out / "contact-sheet.png"
    render_sheet(files["walking"], files["sheet"], scene.GROUND, ball=scene.BALL,
                 character=scene.CHARACTER)
    return files
