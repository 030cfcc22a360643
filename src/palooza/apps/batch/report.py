"""The batch's combined report: one JSON document (schema :data:`SCHEMA`) and an HTML
page listing every shot with its status, its steps' figures and its float-report
picture."""

from __future__ import annotations

import html
import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import palooza
from palooza.apps.batch.plan import Plan
from palooza.apps.batch.run import GOOD, StepResult
from palooza.io.atomic import atomic_path

SCHEMA = "palooza.batch-report/1"


def document(plan: Plan, results: Sequence[StepResult], seconds: float,
             workers: int) -> dict[str, Any]:
    """The combined report as a JSON-able dict."""
    shots: dict[str, list[StepResult]] = {}
    for r in results:
        shots.setdefault(r.shot, []).append(r)
    counts: dict[str, int] = {}
    for r in results:
        counts[r.status] = counts.get(r.status, 0) + 1
    return {
        "schema": SCHEMA, "palooza": palooza.__version__, "plan": str(plan.path),
        "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "wall_s": round(seconds, 3), "workers": workers, "steps": counts,
        "failed_shots": sum(1 for steps in shots.values()
                            if any(r.status not in GOOD for r in steps)),
        "shots": [
            {"shot": shot, "status": _shot_status(steps),
             "steps": [{"step": r.step, "status": r.status, "error": r.error,
                        "seconds": round(r.seconds, 4), "output": r.output,
                        "worker": r.worker, "argv": r.argv,
                        "figures": (r.report or {}).get("figures", {}),
                        "warnings": (r.report or {}).get("warnings", []),
                        "written": (r.report or {}).get("written", [])}
                       for r in steps]}
            for shot, steps in shots.items()],
    }


def _shot_status(steps):
    bad = [r.status for r in steps if r.status not in GOOD]
    return bad[0] if bad else "ok"


def write(plan: Plan, results: Sequence[StepResult], seconds: float, workers: int,
          path: str | os.PathLike[str] | None = None) -> tuple[Path, Path]:
    """Write the JSON report (to ``path``, default the plan's) and the HTML page beside
    it; returns their paths."""
    path = Path(path or plan.report)
    doc = document(plan, results, seconds, workers)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")
    page = path.with_suffix(".html")
    with atomic_path(page) as tmp:
        tmp.write_text(_html(doc, page.parent))
    return path, page


def _figures(step):
    """A short text of a step's headline figures."""
    figures = step["figures"]
    parts = []
    if "frames_written" in figures:
        parts.append(f"{figures['frames_written']} frames")
    checked = figures.get("checked")
    if checked:
        parts.append(f"{checked['what']}: {checked['value']:.4g}")
    for key in ("vertices", "region", "guides"):
        if key in figures:
            parts.append(f"{key} {figures[key]}")
    return "; ".join(parts)


_STYLE = """
body { font: 14px system-ui, sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; }
td, th { border: 1px solid #ccc; padding: 4px 8px; vertical-align: top; text-align: left; }
.ok, .up-to-date { background: #e6f4e6; } .error, .failed-check { background: #fbe3e3; }
.blocked { background: #eee; color: #777; }
img { width: 220px; }
"""


def _html(doc, folder):
    e = html.escape
    step_names = [s["step"] for s in doc["shots"][0]["steps"]] if doc["shots"] else []
    rows = []
    for shot in doc["shots"]:
        cells = []
        picture = ""
        for step in shot["steps"]:
            text = e(step["error"]) if step["error"] else e(_figures(step))
            cells.append(f'<td class="{e(step["status"])}"><b>{e(step["status"])}</b> '
                         f'{step["seconds"]:.2f} s<br>{text}</td>')
            for written in step["written"]:
                if written.endswith(".png"):
                    rel = os.path.relpath(Path(written).resolve(), folder)
                    picture = f'<a href="{e(rel)}"><img src="{e(rel)}" alt="float heights"></a>'
        rows.append(f'<tr><td class="{e(shot["status"])}">{e(Path(shot["shot"]).name)}<br>'
                    f'<b>{e(shot["status"])}</b></td>{"".join(cells)}<td>{picture}</td></tr>')
    counts = ", ".join(f"{n} {k}" for k, n in sorted(doc["steps"].items()))
    head = "".join(f"<th>{e(n)}</th>" for n in step_names)
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>palooza batch: "
            f"{e(Path(doc['plan']).name)}</title><style>{_STYLE}</style></head><body>"
            f"<h1>palooza batch: {e(Path(doc['plan']).name)}</h1>"
            f"<p>{len(doc['shots'])} shots, {doc['failed_shots']} failed; steps: {e(counts)}; "
            f"{doc['wall_s']:.1f} s on {doc['workers']} workers; {e(doc['finished'])}</p>"
            f"<table><tr><th>shot</th>{head}<th>float report</th></tr>{''.join(rows)}"
            f"</table></body></html>\n")
