"""Link a walk cycle to a shot's character, or retime its blocking to the cycle.

``palooza cycle`` and ``palooza retime`` as jobs. A cycle that is a USD asset
referenced on the character is played with value clips; otherwise the cycle frame is
authored as ``palooza:cycleFrame`` for the rig to read.
"""

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pxr import Sdf, Usd, Vt

from palooza import cycle
from palooza.errors import PaloozaError
from palooza.geometry import quaternion
from palooza.geometry.path import keyed_curve
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange
from palooza.usd.track import Track, author_track, read_track

CYCLE_FRAME = "palooza:cycleFrame"
SOURCE_TIME = "palooza:sourceTime"


@dataclass(frozen=True)
class CycleAsset:
    """An animated layer referenced on the character: the cycle to play through clips."""

    path: Path
    prim_path: Sdf.Path
    start: float


def _animated(layer_handle):
    found = []

    def visit(path):
        if not found and path.IsPropertyPath() and layer_handle.ListTimeSamplesForPath(path):
            found.append(path)

    layer_handle.Traverse(Sdf.Path.absoluteRootPath, visit)
    return bool(found)


def cycle_asset(path: str | os.PathLike, prim_path: str | Sdf.Path | None = None) -> CycleAsset:
    """The cycle in the USD file at ``path``: its ``prim_path``, else its defaultPrim."""
    if not Path(path).is_file():
        raise PaloozaError(f"{path}: no such cycle asset")
    asset = stage.open_layer(path)
    if not _animated(asset):
        raise PaloozaError(f"{path}: no time samples, so it is not a cycle")
    # A text path is taken as Sdf.Path (a str has no isEmpty: it used to raise here).
    cycle_prim = Sdf.Path() if prim_path is None else Sdf.Path(str(prim_path))
    if cycle_prim.isEmpty:
        if not asset.defaultPrim:
            raise PaloozaError(f"{path}: no defaultPrim to play as the cycle")
        cycle_prim = Sdf.Path.absoluteRootPath.AppendChild(asset.defaultPrim)
    start = asset.startTimeCode if asset.HasStartTimeCode() else 0.0
    return CycleAsset(Path(asset.realPath).resolve(), cycle_prim, float(start))


def referenced_cycle(prim: Usd.Prim) -> tuple[Sdf.Path, CycleAsset] | None:
    """``(holder path, CycleAsset)`` of the animated asset referenced on ``prim`` or on
    one of its children, or None; two such references are ambiguous and rejected."""
    found = {}
    for holder in (prim, *prim.GetChildren()):
        for spec in holder.GetPrimStack():
            for ref in spec.referenceList.GetAddedOrExplicitItems():
                path = ref.assetPath and spec.layer.ComputeAbsolutePath(ref.assetPath)
                asset = stage.open_layer(path) if path and Path(path).is_file() else None
                if asset is not None and _animated(asset):
                    found[holder.GetPath(), path] = cycle_asset(path, ref.primPath)
    if len(found) > 1:
        names = ", ".join(f"{Path(a).name} on {h}" for h, a in found)
        raise PaloozaError(f"{prim.GetPath()} has several animated references ({names}): "
                           f"cannot tell which is the cycle")
    return next(((h, a) for (h, _), a in found.items()), None)


def clip_times(frames: ArrayLike, phase: ArrayLike, cycle_length: float,
               start: float) -> list[tuple[float, float]]:
    """(stage time, clip time) pairs playing a looping cycle at the unwrapped ``phase``.

    Each frame maps to ``start + phase mod cycle_length``. Where the phase crosses a
    multiple of the cycle length between two frames, a jump discontinuity (two pairs at
    the same stage time, USD's notation) wraps the clip at the exact crossing time.
    """
    frames, phase = np.asarray(frames, dtype=float), np.asarray(phase, dtype=float)
    c = cycle_length
    pairs = [(frames[0], start + np.mod(phase[0], c))]
    for i in range(1, len(frames)):
        a, b = phase[i - 1], phase[i]
        if b > a:
            wraps = np.arange(np.floor(a / c) + 1, np.floor(b / c) + 1)
            ends = (start + c, start)
        else:
            wraps = np.arange(np.floor(a / c), np.floor(b / c), -1)
            ends = (start, start + c)
        for k in wraps:
            when = frames[i - 1] + (k * c - a) / (b - a) * (frames[i] - frames[i - 1])
            pairs.extend((float(when), e) for e in ends)
        pairs.append((frames[i], start + np.mod(b, c)))
    return [p for i, p in enumerate(pairs) if i == 0 or p != pairs[i - 1]]


def author_clips(prim: Usd.Prim, asset: CycleAsset, asset_path: str,
                 times: list[tuple[float, float]]) -> None:
    """Play ``asset`` on ``prim`` through value clips with the given ``times`` pairs;
    ``asset_path`` is its path as written (relative to the output layer)."""
    clips = Usd.ClipsAPI(prim)
    clips.SetClipAssetPaths(Sdf.AssetPathArray([Path(asset_path).as_posix()]))
    clips.SetClipPrimPath(str(asset.prim_path))
    clips.SetClipActive(Vt.Vec2dArray([(float(times[0][0]), 0.0)]))
    clips.SetClipTimes(Vt.Vec2dArray([(float(t), float(c)) for t, c in times]))


def cycle_stage(shot_stage: Usd.Stage, prim_path: str, stride: float, cycle_length: float,
                forward: ArrayLike = (0, 0, 1), start: float = 0.0,
                asset: str | os.PathLike | None = None,
                frames: "FrameRange | str | None" = None
                ) -> tuple[np.ndarray, np.ndarray, tuple[Usd.Prim, CycleAsset] | None]:
    """Link a walk cycle to the character at ``prim_path``; author it into the edit target.

    The cycle advances with the distance the character travels along the ground
    (:func:`palooza.cycle.cycle_frames`, backwards where it moves against its
    ``forward`` axis). The cycle asset is ``asset`` (a USD file, referenced on a new child
    ``<prim>/Cycle`` by a path relative to the edit target's layer) or else the animated
    asset already referenced on the character or one of its children; it is played by
    value clips (clip time = the asset's startTimeCode + cycle frame). With no asset at
    all, ``palooza:cycleFrame`` (in [0, cycle_length)) is authored on every frame for the
    rig to read. Clip values are as strong as the edit target's layer, so they win over
    same-named attributes in the shot: a cycle asset should animate the prims below its
    root, not the root's own transform (the character's path). frames: a
    :class:`~palooza.usd.frames.FrameRange` to write: the cycle advances from the first
    frame, so every frame is solved and only the range's cycle frames (or clip times)
    are authored.
    Returns the frames, the unwrapped cycle frames and the (holder path, asset) or None,
    over the range when one is given.
    """
    up = stage.stage_info(shot_stage).up
    track = read_track(shot_stage, prim_path, span=frames)
    facing = quaternion.rotate(track.rotations, np.asarray(forward, dtype=float))
    phase = cycle.cycle_frames(track.positions, stride, cycle_length, normals=up,
                               facing=facing, start=start, wrap=False)
    times = track.written_frames
    if track.written is not None:
        phase = phase[track.written]
    found: tuple[Sdf.Path, CycleAsset] | None
    if asset is not None:
        found = (Sdf.Path(prim_path).AppendChild("Cycle"), cycle_asset(asset))
    else:
        found = referenced_cycle(shot_stage.GetPrimAtPath(prim_path))
    prim = shot_stage.OverridePrim(prim_path)
    if found is None:
        attr = prim.CreateAttribute(CYCLE_FRAME, Sdf.ValueTypeNames.Double)
        layer.set_samples(attr, times, np.mod(phase, cycle_length))
    else:
        holder, clip = found
        relative = layer.asset_path(shot_stage, clip.path)
        if asset is not None:
            shot_stage.DefinePrim(holder).GetReferences().AddReference(relative, clip.prim_path)
        author_clips(shot_stage.GetPrimAtPath(holder), clip, relative,
                     clip_times(times, phase, cycle_length, clip.start))
    return times, phase, found


def cycle_shot(input_path: str | os.PathLike, prim_path: str, output_path: str | os.PathLike,
               stride: float, cycle_length: float, **options: Any
               ) -> tuple[np.ndarray, np.ndarray, tuple[Usd.Prim, CycleAsset] | None]:
    """:func:`cycle_stage` on the shot at ``input_path``, written as a layer over it."""
    return layer.write_over(input_path, output_path, cycle_stage, prim_path, stride,
                            cycle_length, inputs=[options.get("asset")], **options)


def retime_stage(shot_stage: Usd.Stage, prim_path: str, stride: float, cycle_length: float,
                 ease: float = 0.0,
                 min_speed: float | None = None,
                 frames: "FrameRange | str | None" = None) -> tuple[np.ndarray, np.ndarray]:
    """Retime the blocking of ``prim_path`` to the cycle's speed; author it into the edit
    target.

    The output frames start at the prim's first frame; output frame k shows the prim's
    world pose at source time ``first + retime(...)[k]`` (:func:`palooza.cycle.retime`):
    the position on the keyed path, the rotation as USD interpolates it. The source time
    is authored as ``palooza:sourceTime`` so other animation can follow the same timing.
    frames: a :class:`~palooza.usd.frames.FrameRange` of output frames to write (the
    whole blocking is retimed first; sub-frames name no output frame).
    Returns the output frames and source times (of the range when one is given).
    """
    track = read_track(shot_stage, prim_path)
    source = cycle.retime(track.positions, stride, cycle_length, ease=ease,
                          min_speed=min_speed)
    first = track.frames[0]
    out = first + np.arange(len(source), dtype=float)
    prim = shot_stage.GetPrimAtPath(prim_path)
    positions = keyed_curve(track.positions)(source)
    rotations = stage.world_rotations(stage.procedural_matrices(prim, first + source))
    written = None if frames is None else FrameRange.of(frames).pick(out, prim_path)
    retimed = Track(out, positions, rotations, stage.parent_matrices(prim, out),
                    track.scale, track.custom, written)
    author_track(shot_stage, prim_path, retimed, positions, rotations)
    attr = shot_stage.GetPrimAtPath(prim_path).CreateAttribute(SOURCE_TIME,
                                                               Sdf.ValueTypeNames.Double)
    rows = slice(None) if written is None else written
    layer.set_samples(attr, out[rows], first + source[rows])
    layer.extend_end_time(shot_stage, out[-1])
    return out[rows], first + source[rows]


def retime_shot(input_path: str | os.PathLike, prim_path: str, output_path: str | os.PathLike,
                stride: float, cycle_length: float,
                **options: Any) -> tuple[np.ndarray, np.ndarray]:
    """:func:`retime_stage` on the shot at ``input_path``, written as a layer over it."""
    return layer.write_over(input_path, output_path, retime_stage, prim_path, stride,
                            cycle_length, **options)
