"""``palooza batch``: a plan of shots and steps run on Dask distributed, a front-end over
the palooza commands (and through them the :mod:`palooza.shot` jobs).

:mod:`.plan` reads and checks the TOML plan, :mod:`.run` builds the Dask graph (one task
per shot and step) and runs it, :mod:`.report` writes the combined JSON and HTML report.
"""

from palooza.apps.batch.plan import Plan, Step, load_plan
from palooza.apps.batch.report import write as write_report
from palooza.apps.batch.run import StepResult, connect, run_plan, run_step

__all__ = ["Plan", "Step", "StepResult", "connect", "load_plan", "run_plan", "run_step",
           "write_report"]
