"""The contact sheet: the shot's frames drawn by :func:`palooza.shot.render.render_stage`,
in a grid, each titled with its frame and contact gaps, with the gap colour scale.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap, Normalize  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402
from pxr import Usd  # noqa: E402

from palooza.io.atomic import atomic_path  # noqa: E402
from palooza.shot.render import ShotPictures, gap_colors, render_stage  # noqa: E402
from palooza.usd.stage import open_stage, stage_info, transform_times  # noqa: E402

SHEET_FRAMES = 12

def shot_range(stage: Usd.Stage, prims: list[Usd.Prim]) -> tuple[float, float]:
    """(first, last): the stage's time range if authored, else the prims' transform
    samples, else (0, 0)."""
    if stage.HasAuthoredTimeCodeRange():
        return stage.GetStartTimeCode(), stage.GetEndTimeCode()
    times = sorted(t for p in prims if p and p.IsValid() for t in transform_times(p))
    return (times[0], times[-1]) if times else (0.0, 0.0)


def render_sheet(shot: str | Path, output: str | Path, ground: str, ball: str | None = None,
                 character: str | None = None, frames: ArrayLike | None = None,
                 camera: str | None = None, contacts: list[str] | None = None,
                 columns: int = 4, frame_dir: str | Path | None = None,
                 tile: tuple[int, int] = (400, 300)) -> ShotPictures:
    """Draw ``frames`` of SHOT (default: 12 spread over the shot) and write the contact
    sheet PNG to ``output``, and each frame as ``frame_dir/NAME.####.png`` if given.

    ground, ball, character, camera, contacts: as for
    :func:`palooza.shot.render.render_stage`. Returns its :class:`ShotPictures`.
    """
    stage = open_stage(shot)
    if frames is None:
        first, last = shot_range(stage, [stage.GetPrimAtPath(p) for p in (ball, character) if p])
        frames = np.unique(np.round(np.linspace(first, last, SHEET_FRAMES)))
    pictures = render_stage(stage, frames, ground, ball=ball, character=character,
                            camera=camera, contacts=contacts, width=tile[0], height=tile[1])
    title = f"{Path(shot).name} through {pictures.camera or 'a framing camera'}"
    write_sheet(pictures, output, title, columns, stage_info(stage).meters_per_unit)
    if frame_dir is not None:
        Path(frame_dir).mkdir(parents=True, exist_ok=True)
        for path, image in zip(frame_files(shot, frame_dir, pictures.frames),
                               pictures.images, strict=True):
            with atomic_path(path) as tmp:
                plt.imsave(tmp, image, format="png")
    return pictures


def frame_files(shot: str | Path, frame_dir: str | Path, frames: ArrayLike) -> list[Path]:
    """The numbered PNGs :func:`render_sheet` writes for ``frames`` of SHOT into
    ``frame_dir``: ``NAME.####.png``, NAME the shot's stem, #### the frame rounded."""
    stem = Path(shot).stem
    return [Path(frame_dir) / f"{stem}.{int(round(t)):04d}.png"
            for t in np.asarray(frames, dtype=np.float64).ravel()]


def write_sheet(pictures: ShotPictures, path: str | Path, title: str, columns: int,
                meters_per_unit: float) -> str | Path:
    """Lay the pictures out ``columns`` wide, each titled with its frame and largest gap."""
    n = len(pictures.frames)
    columns = max(1, min(columns, n))
    rows = -(-n // columns)
    h, w = pictures.images.shape[1:3]
    fig = plt.figure(figsize=(columns * w / 100, rows * (h + 34) / 100 + 0.9), dpi=100)
    grid = fig.add_gridspec(rows + 1, columns, height_ratios=[*([1] * rows), 0.06],
                            left=0.01, right=0.99, top=1 - 0.7 / fig.get_figheight(),
                            bottom=0.04, hspace=0.22, wspace=0.03)
    fig.suptitle(title, fontsize=11, y=1 - 0.12 / fig.get_figheight(), va="top")
    for k, (t, image) in enumerate(zip(pictures.frames, pictures.images, strict=True)):
        ax = fig.add_subplot(grid[k // columns, k % columns])
        ax.imshow(image, interpolation="nearest")
        ax.set_axis_off()
        gaps = {name: g[k] for name, g in pictures.gaps.items()}
        worst = max(gaps.items(), key=lambda item: abs(item[1]), default=None)
        label = f"frame {t:g}"
        if worst is not None:
            label += f"   largest gap {worst[0]} {worst[1]:+.3g}"
        ax.set_title(label, fontsize=8, loc="left", pad=3,
                     color=gap_colors(worst[1], pictures.gap_scale) * 0.8 if worst else "k")
    bar = fig.add_subplot(grid[rows, :])
    scale = pictures.gap_scale
    values = np.linspace(-scale, scale, 256)
    colorbar = fig.colorbar(plt.cm.ScalarMappable(Normalize(-scale, scale),
                                                  ListedColormap(gap_colors(values, scale))),
                            cax=bar, orientation="horizontal")
    colorbar.set_label(f"contact gap to the limit surface (scene units; 1 unit = "
                       f"{meters_per_unit:g} m): the feet and the marker under the ball, "
                       "below 0 sinking, above 0 floating", fontsize=8)
    colorbar.ax.tick_params(labelsize=7)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return path
