"""Shot-level jobs: read a USD shot, run a solver, author the result.

Each job has a stage form (``roll_stage``, ...) that takes an open ``Usd.Stage`` and
authors into its current edit target with no file I/O, for DCC applications, pipeline
scripts and the batch runner; and a path form (``roll_shot``, ...) that opens the shot,
edits a new layer that sublayers it and saves that layer atomically (what the command
line runs).
"""

from palooza.shot.contact import contact_shot, contact_stage
from palooza.shot.cycle import cycle_shot, cycle_stage, retime_shot, retime_stage
from palooza.shot.dent import dent_file, dent_shot, dent_stage
from palooza.shot.float_report import (
    float_report,
    float_report_stage,
    float_series,
    float_series_stage,
)
from palooza.shot.orient import orient_shot, orient_stage
from palooza.shot.rig import GuideSpec, rig_shot, rig_stage
from palooza.shot.roll import roll_shot, roll_stage

__all__ = [
    "GuideSpec",
    "contact_shot",
    "contact_stage",
    "cycle_shot",
    "cycle_stage",
    "dent_file",
    "dent_shot",
    "dent_stage",
    "float_report",
    "float_report_stage",
    "float_series",
    "float_series_stage",
    "orient_shot",
    "orient_stage",
    "retime_shot",
    "retime_stage",
    "rig_shot",
    "rig_stage",
    "roll_shot",
    "roll_stage",
]
