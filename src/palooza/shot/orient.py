"""Orient a shot's character along its path: ``palooza orient`` as a function."""

from palooza import orient
from palooza.shot.track import read_track, write_pose
from palooza.usd import stage


def orient_shot(input_path, prim_path, output_path, forward=(0, 0, 1), ball=None,
                min_speed=None, smoothing=0.0):
    """Aim the character at ``prim_path`` along its motion and write a layer over the input.

    forward: the character's forward axis at rest; its up axis is the stage's up axis,
    which is also the ground normal. ball: prim path of a ball whose motion (the rolling
    data) drives the aim instead of the character's own; the character keeps its own
    positions. min_speed, smoothing: see :func:`palooza.orient.aim`. Returns the track
    of the character and the (N, 4) world orientations.
    """
    shot = stage.open_stage(input_path)
    up = stage.stage_info(shot).up
    driver = read_track(shot, ball) if ball else None
    track = read_track(shot, prim_path, None if driver is None else driver.frames)
    source = track if driver is None else driver
    q = orient.aim(source.positions, normals=up, forward=forward, up=up, min_speed=min_speed,
                   smoothing=smoothing)
    write_pose(input_path, output_path, prim_path, track, track.positions, q)
    return track, q
