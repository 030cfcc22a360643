"""What every command shares for farms: ``--frames``, ``--report``, ``--fail-above`` and
``--skip-unchanged``, declared once and put on a command with one decorator.

``@reported(...)`` hands the command a :class:`Run` that collects what was read and
written, per-frame figures and warnings, writes them as a JSON report (schema
:data:`SCHEMA`, documented in docs/reports.md), records a content hash of the inputs
and options in the output layer (:mod:`palooza.usd.provenance`) and skips the work when
that hash says the output is up to date.
"""

import functools
import json
import math
import time
from pathlib import Path

import click
import numpy as np
from rich.console import Console

import palooza
from palooza.apps.cli.options import NON_NEGATIVE
from palooza.errors import PaloozaError
from palooza.io.atomic import atomic_path
from palooza.usd import provenance
from palooza.usd.frames import FrameRange

SCHEMA = "palooza.report/1"
# Options that say where results go or how to judge them; they do not change a result.
NOT_RESULT = ("report", "skip_unchanged", "fail_above")


class CheckFailed(click.ClickException):
    """A --fail-above threshold was exceeded: the output and report are written, exit 3
    (apart from bad input, 2, and internal errors, 1, so a farm can tell a QC failure)."""

    exit_code = 3


def _frames_callback(ctx, param, value):
    return FrameRange.of(value)


FRAMES = click.option(
    "--frames", default=None, callback=_frames_callback,
    help="Frames to write, A-B or A-BxSTEP (x0.5: sub-frames); default: every frame. Tools "
         "that integrate over time solve from the first sample and write only the range.")


def _jsonable(value):
    if isinstance(value, FrameRange):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


class Run:
    """One command's run as its report sees it.

    Commands call :meth:`wrote`, :meth:`series`, :meth:`figure`, :meth:`warn` and, for
    QC gates, :meth:`check`; they pass :attr:`layer_data` to the job's path form so the
    output layer records its provenance. A command that runs on (a server) may
    :meth:`save` its report before it ends; it is saved again when the command ends.
    """

    def __init__(self, command, params, inputs, outputs, files=None):
        self.started = time.perf_counter()  # total_s includes the hashing below
        self.command = command
        # An input that names no file (dent's --region as a primvar) is an option.
        self.inputs = {k: params[k] for k in inputs if params.get(k)
                       and Path(params[k]).is_file()}
        self.outputs = _named(params, outputs)
        self.options = _jsonable({k: v for k, v in params.items()
                                  if k not in (*NOT_RESULT, *self.inputs, *outputs)})
        files = files or provenance.Files()
        self.read = [p for value in self.inputs.values()
                     for p in provenance.layer_files(value, files)]
        self.hash = provenance.digest(command, self.options, self.read, palooza.__version__,
                                      files)
        self.written, self.per_frame, self.figures, self.warnings = [], [], {}, []
        self.fail_above = self.worst = None
        self.status, self.error = "ok", None
        self.report_path, self.timings = None, {}

    @property
    def layer_data(self):
        """``customLayerData`` for the output layer (see :func:`provenance.stamp`)."""
        return provenance.stamp(self.command, self.options, self.hash, palooza.__version__)

    def wrote(self, *paths):
        self.written.extend(str(p) for p in paths)

    def figure(self, name, value):
        self.figures[name] = _jsonable(value)

    def series(self, name, frames, values, unit=None):
        """A per-frame figure: ``values`` on ``frames``."""
        self.per_frame.append({"name": name, "unit": unit, "frames": _jsonable(frames),
                               "values": _jsonable(values)})

    def frames(self, frames):
        """Record the frames written; returns them."""
        self.figure("frames_written", len(frames))
        if len(frames):
            self.figure("frame_range", [frames[0], frames[-1]])
        return frames

    def contact(self, correction):
        """Figures of one :class:`palooza.shot.contact.Correction`; the checked figure
        is the largest gap corrected over every prim."""
        c = correction
        self.series(f"{c.path} gap", c.frames, c.gap, "stage units")
        self.series(f"{c.path} moved", c.frames, c.moved)
        (up, up_at), (down, down_at) = c.largest_float, c.largest_sink
        self.figure(c.path, {"frames": len(c.frames), "moved": int(c.moved.sum()),
                             "largest_float": up, "largest_float_frame": up_at,
                             "deepest_sink": down, "deepest_sink_frame": down_at})
        if (~c.moved).any():
            self.warn(f"{c.path}: {int((~c.moved).sum())} of {len(c.frames)} frames in the "
                      f"air (gap above the tolerance), left as animated")
        worst = max(up, -down)
        if self.worst is None or worst > self.worst:
            at = up_at if up >= -down else down_at
            self.check(worst, f"{c.path} gap corrected at frame {at:g}")

    def floats(self, reports):
        """Figures of a list of :class:`palooza.shot.float_report.FloatReport`; returns
        the one where the stand-in floats highest (the checked figure)."""
        frames = [r.frame for r in reports]
        self.series("largest height", frames, [r.heights[r.highest] for r in reports],
                    "stage units")
        self.series("lowest height", frames, [r.heights[r.lowest] for r in reports],
                    "stage units")
        self.series("mean height", frames, [r.mean for r in reports], "stage units")
        worst = max(reports, key=lambda r: r.heights[r.highest])
        self.figure("highest", {"frame": worst.frame, "height": worst.heights[worst.highest],
                                "face": int(worst.face[worst.highest]),
                                "point": worst.points[worst.highest]})
        self.check(worst.heights[worst.highest],
                   f"{worst.ground} stand-in height at frame {worst.frame:g}")
        return worst

    def dent(self, dented):
        """Figures of a :class:`palooza.shot.dent.Dented`: counts, the largest and RMS
        motion of the region over every frame, and per frame when the mesh is animated."""
        d = dented
        self.figure("vertices", d.vertices)
        self.figure("region", d.region)
        self.figure("frames", d.frames)
        worst = int(np.argmax(d.largest))
        # Every frame moves the same vertices, so the RMS over all is that of the frames'.
        self.figure("motion", {"largest": d.largest[worst], "largest_frame": d.times[worst],
                               "rms": float(np.sqrt(np.mean(d.rms ** 2)))})
        if d.times[0] is not None:
            self.series("region largest motion", d.times, d.largest, "stage units")
            self.series("region RMS motion", d.times, d.rms, "stage units")

    def pictures(self, pictures):
        """Figures of a :class:`palooza.shot.render.ShotPictures`: the frames drawn, the
        camera, and per contact its gap per frame and the largest (by size)."""
        frames = pictures.frames
        self.figure("frames_drawn", len(frames))
        self.figure("frame_range", [frames[0], frames[-1]])
        self.figure("camera", pictures.camera)
        self.figure("gap_scale", pictures.gap_scale)
        largest = {}
        for name, gap in pictures.gaps.items():
            self.series(f"{name} gap", frames, gap, "stage units")
            worst = int(np.argmax(np.abs(gap)))
            largest[name] = {"gap": gap[worst], "frame": frames[worst]}
        self.figure("largest_gap", largest)
        if not pictures.gaps:
            self.warn("no contacts found: the sheet shows no gaps (name them with --contact)")

    def warn(self, message):
        self.warnings.append(message)

    def timing(self, name, seconds):
        """A timing besides ``total_s``: ``name`` (ending in ``_s``) took ``seconds``."""
        self.timings[name] = round(seconds, 6)

    def save(self):
        """Write the report as it stands (if one was asked for)."""
        if self.report_path:
            write_report(self.report_path, self.document(time.perf_counter() - self.started))

    def check(self, worst, what):
        """Record the checked figure ``worst`` (a distance), described by ``what``;
        with --fail-above, a value above the threshold fails the run."""
        self.worst = float(worst)
        self.figure("checked", {"value": self.worst, "what": what})
        if self.fail_above is not None and self.worst > self.fail_above:
            self.status = "failed-check"
            self.error = (f"{what}: {self.worst:.6g} exceeds --fail-above "
                          f"{self.fail_above:g}")

    def up_to_date(self, report_path):
        """Whether every output exists and records this run's hash: a USD output in its
        metadata, other outputs through the report of the earlier run."""
        if not _present(self.outputs):
            return False
        files = [Path(p) for p in self.outputs.values()]
        layers = [p for p in files if p.suffix.lower() in provenance.USD_SUFFIXES]
        if any(provenance.recorded_hash(p) != self.hash for p in layers):
            return False
        if layers:
            return True
        earlier = _read_json(report_path) if report_path else None
        return bool(earlier and earlier.get("hash") == self.hash
                    and earlier.get("status") == "ok")

    def document(self, seconds):
        return {
            "schema": SCHEMA, "palooza": palooza.__version__, "command": self.command,
            "status": self.status, "error": self.error,
            "options": self.options, "inputs": _jsonable(self.inputs),
            "outputs": _jsonable(self.outputs), "hash": self.hash,
            "read": [str(p) for p in self.read], "written": self.written,
            "figures": self.figures, "per_frame": self.per_frame,
            "fail_above": self.fail_above, "warnings": self.warnings,
            "timings": {"total_s": round(seconds, 6), **self.timings},
        }


def _named(params, names):
    """The parameters ``names`` of ``params`` that were given: ``{name: path}``."""
    return {k: params[k] for k in names if params.get(k)}


def _present(outputs):
    """Whether there are ``outputs`` and each is a file: else nothing is up to date."""
    return bool(outputs) and all(Path(p).is_file() for p in outputs.values())


def _read_json(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def write_report(path, document):
    """Write a report JSON atomically (compact: machines read it, and a batch writes
    thousands)."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(document, separators=(",", ":"), allow_nan=False)
                             + "\n")


def _begin(command, params, inputs, outputs, files=None):
    """The :class:`Run` of ``command`` called with click's ``params``, its report path
    and whether to skip it if up to date; takes the options that are not the run's out
    of ``params``."""
    report_path = params.pop("report")
    skip = params.pop("skip_unchanged", False)
    fail_above = params.pop("fail_above", None)
    run = Run(command, params, inputs, outputs, files)
    run.fail_above, run.report_path = fail_above, report_path
    return run, report_path, skip


def up_to_date(command, argv, files=None):
    """Whether the click ``command`` (made with :func:`reported`) would find its outputs
    up to date and do nothing when called with ``argv`` (the words after its name): the
    command's own parsing and hash, without running it, so a batch can decide before it
    submits anything. files: a :class:`palooza.usd.provenance.Files` shared by many
    checks over the same inputs.

    False unless ``argv`` asks for ``--skip-unchanged``, and when the check cannot be
    made (a missing input, an option the command refuses): running the command then
    reports what is wrong. Without ``--skip-unchanged`` or with an output missing (a
    first run) it is decided before any input is read or hashed.
    """
    inputs, outputs = command.callback.reported_files
    try:
        params = dict(command.make_context(command.name, list(argv)).params)
        if not params.get("skip_unchanged") or not _present(_named(params, outputs)):
            return False
        run, report_path, _ = _begin(command.name, params, inputs, outputs, files)
        return run.up_to_date(report_path)
    except Exception:  # the command, run, says what is wrong
        return False


def reported(inputs=("shot", "asset"), outputs=("output",), check=None, skip=True):
    """Decorator for a command: adds ``--report`` and ``--skip-unchanged`` (and, with
    ``check``, a help text, ``--fail-above``) and calls the command with a :class:`Run`
    as its first argument. A run skipped as up to date prints ``up to date: ...`` and
    writes nothing, its report included.

    inputs, outputs: names of the command's parameters that are files it reads (USD
    ones with every layer they compose) and writes. skip: False for a command that
    makes nothing to be up to date (the viewer): no ``--skip-unchanged``, and a batch
    cannot run it as a step.
    """

    def decorate(command):
        @functools.wraps(command)
        def wrapper(**params):
            run, report_path, skipping = _begin(click.get_current_context().info_name,
                                                params, inputs, outputs)
            if skipping and run.up_to_date(report_path):
                # The report stays that of the run that made the outputs.
                Console(highlight=False, soft_wrap=True).print(
                    f"up to date: {', '.join(map(str, run.outputs.values()))}")
                return
            try:
                command(run, **params)
            except Exception as exc:
                run.status = "error"
                run.error = exc.format_message() if isinstance(exc, click.ClickException) \
                    else str(exc) if isinstance(exc, PaloozaError) \
                    else f"{type(exc).__name__}: {exc}"
                raise
            finally:
                run.save()
            if run.status == "failed-check":
                raise CheckFailed(run.error)

        wrapper.reported_files = (inputs, outputs)  # read by up_to_date
        wrapper = click.option(
            "--report", type=click.Path(dir_okay=False), default=None,
            help="Write a JSON report here: inputs, outputs, per-frame figures, timings "
                 f"(schema {SCHEMA}).")(wrapper)
        if skip:
            wrapper = click.option(
                "--skip-unchanged", is_flag=True,
                help="Do nothing if the outputs exist and were made from the same inputs, "
                     "options and palooza version.")(wrapper)
        if check:
            wrapper = click.option("--fail-above", type=NON_NEGATIVE, default=None,
                                   help=f"Exit with status 3 when {check} exceeds this "
                                        "(stage units).")(wrapper)
        return wrapper

    return decorate
