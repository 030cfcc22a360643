"""Batch plans: a TOML file naming shots (globs) and the chain of palooza commands to run
on each, checked against the commands themselves before anything runs.

```toml
shots = ["shots/*.usda"]          # globs relative to the plan file
output = "out/{stem}.{step}.usda" # {stem}, {step}, {name} (file name), {dir} (its folder)
[[step]]
run = "roll"                      # a palooza command
ball = "/World/Ball"              # its options, named as the long options without "--"
```

Each step reads the previous layer-writing step's output of the same shot (the first
reads the shot). Bad plans get one-line errors naming the file and line.
"""

from __future__ import annotations

import glob
import os
import re
import string
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import click

from palooza.errors import PaloozaError

DEFAULT_OUTPUT = "{dir}/{stem}.{step}.usda"
DEFAULT_REPORT = "batch-report.json"
PLACEHOLDERS = {"stem", "step", "name", "dir"}
# Set by the batch for every step, never by the plan.
RESERVED = {"output", "report", "skip-unchanged", "png"}
_KEY = re.compile(r'^\s*["\']?([A-Za-z0-9_-]+)["\']?\s*=')


@dataclass
class Step:
    """One link of the chain: a command, its name in output paths, its long options
    (argv form, without the shot and outputs), where it was declared and the click
    command that parses them."""

    name: str
    command: str
    options: list[str]
    line: int
    writes_layer: bool
    cli: click.Command | None = field(default=None, repr=False, compare=False)


@dataclass
class Plan:
    path: Path
    shots: list[Path]
    output: str
    report: Path
    steps: list[Step] = field(default_factory=list)
    _outputs: dict = field(default_factory=dict, repr=False, compare=False)

    def output_of(self, shot: Path, step: Step) -> Path:
        """The layer (or, for steps that write no layer, the base name) of ``step`` on
        ``shot``: the output template filled in, relative to the plan's folder."""
        key = shot, step.name
        if key not in self._outputs:  # resolving costs system calls; a batch asks often
            text = self.output.format(stem=shot.stem, step=step.name, name=shot.name,
                                      dir=shot.parent.as_posix())
            path = Path(text)
            self._outputs[key] = (path if path.is_absolute()
                                  else self.path.parent / path).resolve()
        return self._outputs[key]

    def outputs_of(self, shot: Path, step: Step) -> list[Path]:
        """The files ``step`` writes on ``shot``: its layer (or picture), then its report."""
        out = self.output_of(shot, step)
        return [out if step.writes_layer else out.with_suffix(".png"), out.with_suffix(".json")]

    def argv(self, shot: Path, step: Step, source: str | os.PathLike[str],
         force: bool = False) -> list[str]:
        """The command line of ``step`` on ``shot`` reading ``source``: what a shell
        loop of single commands would run. (``--output``, not ``-o``: click looks a
        short option up as a long one first, and its miss costs a millisecond a parse.)"""
        out = self.output_of(shot, step)
        outputs = ["--output", str(out)] if step.writes_layer else \
            ["--png", str(out.with_suffix(".png"))]
        return [step.command, str(source), *step.options, *outputs,
                "--report", str(out.with_suffix(".json")),
                *([] if force else ["--skip-unchanged"])]


def _where(path, line):
    return f"{path}:{line}" if line else str(path)


def _lines(text):
    """Line numbers of the top-level keys and, per ``[[step]]``, of its header and keys."""
    top, steps, section = {}, [], None
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped.startswith("["):
            section = stripped.strip("[] ").strip()
            if stripped.startswith("[[") and section == "step":
                steps.append({"[[step]]": number})
            continue
        match = _KEY.match(line)
        if match:
            target = steps[-1] if section == "step" and steps else top
            target.setdefault(match[1], number)
    return top, steps


def _argv_options(name, value, where):
    """TOML value of the long option ``name`` as command-line words."""
    flag = f"--{name}"
    if isinstance(value, bool):
        return [flag] if value else []
    if isinstance(value, list):
        return [w for item in value for w in _argv_options(name, item, where)]
    if isinstance(value, (str, int, float)):
        return [flag, str(value)]
    raise PaloozaError(f"{where}: option {name!r} must be a string, number, boolean or "
                       f"a list of them")


def _step_commands(commands):
    """The commands a plan may run: those that read a shot, write a report and can
    tell that they are up to date (not the viewer, which serves until stopped)."""
    usable = {}
    for command in commands:
        names = {p.name for p in command.params}
        if {"report", "skip_unchanged"} <= names and ({"shot", "mesh"} & names):
            usable[command.name] = command
    return usable


def _check_options(command, options, where, keys):
    """Parse the step's options exactly as the command line would, so a bad option is
    refused before anything runs."""
    argv = ["SHOT", *options]
    if any(p.name == "output" for p in command.params):
        argv += ["-o", "OUT.usda"]
    try:
        command.make_context(command.name, argv)
    except click.NoSuchOption as exc:
        name = exc.option_name.lstrip("-")
        line = keys.get(name) or keys.get(name.replace("-", "_"))
        raise PaloozaError(f"{_where(where, line)}: {command.name} has no option "
                           f"{name!r}") from None
    except click.ClickException as exc:
        param = getattr(exc, "param", None)
        line = keys.get(param.name.replace("_", "-")) or keys.get(param.name) if param else None
        raise PaloozaError(f"{_where(where, line or keys['[[step]]'])}: "
                           f"{command.name}: {exc.format_message()}") from None
    except PaloozaError as exc:
        raise PaloozaError(f"{_where(where, keys['[[step]]'])}: {command.name}: {exc}") from None


def _shots(patterns, folder, where):
    shots = []
    for pattern in [patterns] if isinstance(patterns, str) else patterns:
        if not isinstance(pattern, str):
            raise PaloozaError(f"{where}: shots must be file names or globs (strings)")
        full = pattern if Path(pattern).is_absolute() else str(folder / pattern)
        found = sorted(glob.glob(full, recursive=True))
        if not found:
            what = "matches no file" if glob.has_magic(pattern) else "no such shot"
            raise PaloozaError(f"{where}: {pattern!r}: {what}")
        shots.extend(Path(f).resolve() for f in found if Path(f).is_file())
    return list(dict.fromkeys(shots))


def load_plan(path: str | os.PathLike[str], commands: Iterable[click.Command]) -> Plan:
    """Read and check the plan at ``path`` against the click ``commands`` it may run."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise PaloozaError(f"{path}: cannot read the plan ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        at = re.search(r"\s*\(at (?:line (\d+), column \d+|end of document)\)", message)
        line = (int(at[1]) if at[1] else len(text.splitlines())) if at else None
        message = message[:at.start()] if at else message
        raise PaloozaError(f"{_where(path, line)}: not a TOML plan: {message}") from None
    top, step_lines = _lines(text)
    unknown = set(data) - {"shots", "output", "report", "step"}
    if unknown:
        key = sorted(unknown)[0]
        raise PaloozaError(f"{_where(path, top.get(key))}: unknown plan key {key!r} "
                           f"(expected shots, output, report and [[step]] tables)")
    if "shots" not in data:
        raise PaloozaError(f"{path}: the plan names no shots (shots = [\"shots/*.usda\"])")
    shots = _shots(data["shots"], path.parent.resolve(), _where(path, top.get("shots")))
    output = data.get("output", DEFAULT_OUTPUT)
    fields = {f for _, f, _, _ in string.Formatter().parse(str(output)) if f is not None}
    if not isinstance(output, str) or fields - PLACEHOLDERS or "step" not in fields:
        raise PaloozaError(f"{_where(path, top.get('output'))}: output must be a path "
                           f"template with {{step}} and only {sorted(PLACEHOLDERS)}")
    report = Path(data.get("report", DEFAULT_REPORT))
    plan = Plan(path.resolve(), shots, output,
                (report if report.is_absolute() else path.parent / report).resolve())
    usable = _step_commands(commands)
    tables = data.get("step", [])
    if not isinstance(tables, list) or not tables:
        raise PaloozaError(f"{path}: the plan has no [[step]] tables")
    if len(step_lines) != len(tables):  # steps as inline tables: step = [{run = ...}]
        step_lines = [{"[[step]]": top.get("step")} for _ in tables]
    for i, (table, keys) in enumerate(zip(tables, step_lines, strict=True)):
        if not isinstance(table, dict):
            raise PaloozaError(f"{_where(path, keys['[[step]]'])}: a step must be a table "
                               f"(run = ... and its options)")
        where = _where(path, keys["[[step]]"])
        run = table.get("run")
        if run not in usable:
            raise PaloozaError(f"{_where(path, keys.get('run', keys['[[step]]']))}: step "
                               f"{i + 1}: unknown command {run!r}; a step can run "
                               f"{', '.join(sorted(usable))}")
        name = str(table.get("name", run))
        if any(s.name == name for s in plan.steps):
            raise PaloozaError(f"{where}: two steps named {name!r}: give one a name = ...")
        options = []
        for key, value in table.items():
            if key in ("run", "name"):
                continue
            option = key.replace("_", "-")
            if option in RESERVED:
                raise PaloozaError(f"{_where(path, keys.get(key))}: {option!r} is set by "
                                   f"the batch (see output in the plan)")
            options += _argv_options(option, value, _where(path, keys.get(key)))
        command = usable[run]
        _check_options(command, options, path, keys)
        writes = any(p.name == "output" for p in command.params)
        plan.steps.append(Step(name, str(run), options, keys["[[step]]"], writes, command))
    # Outputs beside the shots match the shots' glob on a second run: not shots.
    produced = {plan.output_of(shot, step) for shot in shots for step in plan.steps}
    plan.shots = shots = [shot for shot in shots if shot not in produced]
    outputs: dict[Path, str] = {}
    for shot in shots:
        for step in plan.steps:
            out = plan.output_of(shot, step)
            if out in outputs:
                raise PaloozaError(f"{_where(path, top.get('output'))}: {outputs[out]} and "
                                   f"{shot} both write {out}: put {{dir}} or {{name}} in "
                                   f"the output template")
            if out == shot:
                raise PaloozaError(f"{_where(path, top.get('output'))}: {out} would "
                                   f"overwrite its shot")
            outputs[out] = shot
    return plan
