"""Parameter sweeps: one run per value of one scene key, in parallel, resumable.

Each case runs in a process of its own and writes its files into a temporary directory that is
renamed to ``cases/<value>/`` only once the run has finished, so a case directory either holds a
complete run or does not exist. An interrupted sweep run again with the same output directory skips
the finished cases.

Any :class:`concurrent.futures.Executor` can run the cases: the default is a process pool, and a Dask
cluster's ``distributed.Client.get_executor()`` works unchanged provided its workers see the output
directory (Dask itself is not a dependency). The submitted function and its arguments are plain
picklable values.
"""

import csv
import json
import os
import shutil
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from sphref import io
from sphref.scene import apply_overrides, parse_override, read_raw_scene, scene_from_dict
from sphref.simulation import SimulationError, run


@dataclass(frozen=True)
class SweepCase:
    value: object  # the parameter value of this case
    directory: Path  # cases/<value>/ once finished


def case_name(value):
    """Directory name of a case: the value as written, safe for a file name."""
    return str(value).replace("/", "_")


def run_case(raw_scene, assignments, directory):
    """Run one case into ``directory`` atomically; returns the summary. Top-level so it pickles."""
    directory = Path(directory)
    scene = scene_from_dict(apply_overrides(raw_scene, assignments))
    scratch = directory.with_name(directory.name + ".running")
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir(parents=True)
    io.write_atomic(scratch / "scene.toml", scene.to_toml())
    try:
        summary = run(scene, out_dir=scratch).summary
    except SimulationError:
        summary = json.loads((scratch / "summary.json").read_text())
    os.replace(scratch, directory)
    return summary


def run_sweep(scene, param, values, out_dir, overrides=(), executor=None, workers=None):
    """Run ``scene`` once per value of the dotted key ``param``; write sweep.csv and return its rows.

    Parameters
    ----------
    scene : built-in scene name or path to a TOML file.
    param : dotted key, e.g. ``materials.projectile.yield_stress``.
    values : parameter values (numbers or strings, as on the command line).
    overrides : further ``KEY=VALUE`` assignments applied to every case.
    executor : a concurrent.futures.Executor; default a ProcessPoolExecutor with ``workers`` processes.
    """
    out_dir = Path(out_dir)
    (out_dir / "cases").mkdir(parents=True, exist_ok=True)
    raw = apply_overrides(read_raw_scene(scene), overrides)
    cases = []
    for value in values:
        assignment = f"{param}={value}"
        _, parsed = parse_override(assignment)
        scene_from_dict(apply_overrides(raw, [assignment]))  # refuse a bad value before any run starts
        cases.append((parsed, assignment, SweepCase(parsed, out_dir / "cases" / case_name(value))))
    pending = [(assignment, case) for _, assignment, case in cases if not (case.directory / "summary.json").exists()]
    if pending:
        own_executor = executor is None
        executor = executor or ProcessPoolExecutor(max_workers=workers or os.cpu_count())
        try:
            futures = [executor.submit(run_case, raw, [assignment], str(case.directory)) for assignment, case in pending]
            for future in futures:
                future.result()
        finally:
            if own_executor:
                executor.shutdown()
    rows = [_row(param, case) for _, _, case in cases]
    _write_csv(out_dir / "sweep.csv", rows)
    return rows


def _row(param, case):
    summary = json.loads((case.directory / "summary.json").read_text())
    row = {
        "value": case.value,
        "coefficient_of_restitution": summary.get("coefficient_of_restitution"),
        "separated": summary.get("separated"),
        "status": summary["status"],
        "time": summary["time"],
        "wall_time_s": summary["wall_time_s"],
    }
    for body, strain in summary["max_plastic_strain"].items():
        row[f"max_plastic_strain_{body}"] = strain
    row["directory"] = str(case.directory)
    return row


def _write_csv(path, rows):
    columns = list(dict.fromkeys(key for row in rows for key in row))
    temporary = Path(str(path) + ".tmp")
    with open(temporary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    os.replace(temporary, path)


def read_sweep(path):
    """sweep.csv as a list of dicts of strings."""
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))
