"""report.md (a table, then one section per check with its numbers and figures) and results.json."""

import json
import math
import platform
import time

import numpy as np
import scipy

HEADER = """# sphref verification report

Analytic checks of the solver. Each row compares one measured number with its analytic
value under the tolerance written next to it in the check's module (`verification/`), with the reason
for that tolerance. A check that fails stays in the report, failed, with its numbers.
Regenerate with `python -m verification --{mode} --out DIR` (or `sphref verify --{mode}`).
"""


def _number(value, spec=".4g"):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return format(value, spec)


def _cell(text):
    return str(text).replace("|", "\\|")


def write_report(records, module_docs, mode, out_dir, seconds):
    passed = sum(r.passed for r in records)
    lines = [HEADER.format(mode=mode)]
    lines.append(
        f"**Mode:** {mode} · **checks:** {len(records)} · **passed:** {passed} · "
        f"**failed:** {len(records) - passed} · "
        f"**total time:** {seconds:.1f} s · generated {time.strftime('%Y-%m-%d %H:%M')} with Python "
        f"{platform.python_version()}, NumPy {np.__version__}, SciPy {scipy.__version__}\n")
    lines.append("| check | name | quantity | measured | analytic | error | tolerance | result | observed order | time (s) |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|")
    for r in records:
        kind = {"relative": "rel.", "absolute": "abs.", "at most": "≤"}[r.comparison]
        lines.append(
            f"| {_cell(r.check)} | `{r.name}` | {_cell(r.quantity)} | {_number(r.measured)} | {_number(r.analytic)} | "
            f"{_number(r.error, '.3g')} | {kind} {_number(r.tolerance, '.3g')} | {'**pass**' if r.passed else '**FAIL**'} | "
            f"{_number(r.order, '.2f')} | {r.seconds:.1f} |")
    failed = [r for r in records if not r.passed]
    if failed:
        lines.append("\n**Failed checks** (details and numbers in their sections below):\n")
        for r in failed:
            what = r.failure.strip().splitlines()[-1] if r.failure else (
                f"measured {_number(r.measured, '.4g')} vs analytic {_number(r.analytic, '.4g')}: error "
                f"{_number(r.error, '.3g')} > tolerance {_number(r.tolerance, '.3g')}")
            lines.append(f"- `{r.name}` — {_cell(what)}")
    checks = list(dict.fromkeys(r.check for r in records))
    for check in checks:
        lines.append(f"\n## {check}\n")
        doc = module_docs.get(check)
        if doc:
            lines.append(doc.strip() + "\n")
        shown = set()
        for r in (r for r in records if r.check == check):
            lines.append(f"### `{r.name}` — {'pass' if r.passed else 'FAIL'}\n")
            lines.append(f"{r.quantity}.\n")
            lines.append(f"- measured **{_number(r.measured, '.6g')}**, analytic **{_number(r.analytic, '.6g')}**, "
                         f"error {_number(r.error, '.3g')} ({r.comparison}), tolerance {_number(r.tolerance, '.3g')}")
            lines.append(f"- tolerance: {r.tolerance_reason}")
            lines.append(f"- observed order: {_number(r.order, '.2f')}" + (f" ({r.order_note})" if r.order_note else ""))
            lines.append(f"- time: {r.seconds:.1f} s\n")
            if r.failure:
                lines.append("The check could not be completed:\n\n```\n" + r.failure + "\n```\n")
            if r.details:
                lines.append(r.details + "\n")
            if r.figure and r.figure not in shown:
                shown.add(r.figure)
                lines.append(f"![{r.name}]({r.figure})\n")
    (out_dir / "report.md").write_text("\n".join(lines) + "\n")
    (out_dir / "results.json").write_text(json.dumps(
        {"mode": mode, "seconds": seconds, "passed": passed, "failed": len(records) - passed,
         "records": [r.to_dict() for r in records]}, indent=2) + "\n")
