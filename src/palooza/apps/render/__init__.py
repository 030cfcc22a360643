"""``palooza render``: contact sheets of a shot drawn in software (no GPU, no browser),
laid out by :mod:`.sheet` over the job :func:`palooza.shot.render.render_stage`."""

from palooza.apps.render.sheet import frame_files, render_sheet

__all__ = ["frame_files", "render_sheet"]
