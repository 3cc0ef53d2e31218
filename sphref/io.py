"""Files a run writes: scene.toml, history.csv, summary.json and .npz snapshots.

Every file is written atomically (to a temporary name, then renamed), so an interrupted or failed run
never leaves a half-written file and never destroys one already written.
"""

import csv
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np

SNAPSHOT_FIELDS = ("x", "v", "rho", "S", "eps_p", "sigma_y", "body", "fixed")
EVOLVING_FIELDS = ("x", "v", "rho", "S", "eps_p", "sigma_y")  # what a step changes
SNAPSHOT_NAME = re.compile(r"snapshot_\d{5}\.npz")


def write_atomic(path, text):
    """Write ``text`` to ``path`` via a temporary file and a rename."""
    path = Path(path)
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def install_directory(new, target):
    """Put the directory ``new`` in place of whatever ``target`` held (if anything), by renames, so that
    ``target`` always holds either the old contents or the new ones, whole."""
    new, target = Path(new), Path(target)
    if target.exists():
        old = target.with_name(target.name + ".old")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(target, old)
        os.replace(new, target)
        shutil.rmtree(old)
    else:
        os.replace(new, target)


def save_figure(fig, path):
    """Save a matplotlib figure as PNG atomically."""
    path = Path(path)
    temporary = path.with_name(path.stem + ".tmp.png")
    fig.savefig(temporary, dpi=120)
    os.replace(temporary, path)


def write_json(path, data):
    write_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def snapshot_path(directory, index):
    return Path(directory) / f"snapshot_{index:05d}.npz"


def write_npz(path, arrays):
    """Save a dict of arrays as an .npz readable with ``allow_pickle=False``, via a temporary file and a rename."""
    path = Path(path)
    temporary = path.with_name(path.stem + ".tmp.npz")
    np.savez(temporary, **arrays)
    os.replace(temporary, path)


def write_snapshot(path, particles, time, step, run_state=None, state_arrays=None):
    """Save the particle state at ``time`` as an .npz readable with ``allow_pickle=False``.

    ``run_state`` (optional) is what a resume needs besides the particles: nested dicts of JSON values
    and NumPy arrays, stored as one JSON text ``run_state`` with its arrays beside it.
    ``state_arrays`` (optional) are the fields of a state file (:func:`sphref.state.state_arrays`),
    which make the snapshot one (docs/oracle.md).
    """
    arrays = {name: getattr(particles, name) for name in SNAPSHOT_FIELDS}
    arrays |= {"time": time, "step": step, "body_names": np.array(particles.body_names)} | (state_arrays or {})
    if run_state is not None:
        resume_arrays = {}
        arrays["run_state"] = np.array(json.dumps(_arrays_out(run_state, "run_state", resume_arrays)))
        arrays |= resume_arrays
    write_npz(path, arrays)


def read_run_state(path):
    """The ``run_state`` stored with a snapshot, or None if it has none."""
    with np.load(path, allow_pickle=False) as data:
        if "run_state" not in data.files:
            return None
        return _arrays_in(json.loads(str(data["run_state"])), data)


def _arrays_out(value, key, arrays):
    """``value`` with every array replaced by a reference to its entry in ``arrays``."""
    if isinstance(value, dict):
        return {k: _arrays_out(v, f"{key}.{k}", arrays) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        arrays[key] = value
        return {"array": key}
    return value


def _arrays_in(value, data):
    if isinstance(value, dict):
        if set(value) == {"array"}:
            return data[value["array"]]
        return {k: _arrays_in(v, data) for k, v in value.items()}
    return value


def read_snapshot(path):
    """Load a snapshot as a dict of arrays (no pickles)."""
    with np.load(path, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def list_snapshots(directory):
    """The complete snapshots in ``directory``, in order (never a temporary file a killed run left)."""
    return sorted(path for path in Path(directory).glob("snapshot_*.npz") if SNAPSHOT_NAME.fullmatch(path.name))


class HistoryWriter:
    """Appends rows to history.csv and flushes each one, so a failed run keeps the rows before it."""

    def __init__(self, path, columns):
        self.columns = list(columns)
        self._file = open(path, "w", newline="")
        self._writer = csv.writer(self._file)
        self._writer.writerow(self.columns)

    @classmethod
    def resume(cls, path, columns, n_rows):
        """Keep the first ``n_rows`` rows of an existing history.csv (rewritten atomically) and append
        after them; returns the writer and those rows, as dicts of floats."""
        with open(path, newline="") as handle:
            lines = list(csv.reader(handle))
        if lines[0] != list(columns) or len(lines) - 1 < n_rows:
            raise ValueError(f"{path} does not hold the {n_rows} rows this run wrote before its snapshot")
        kept = lines[: n_rows + 1]
        temporary = Path(path).with_name(Path(path).name + ".tmp")
        with open(temporary, "w", newline="") as handle:
            csv.writer(handle).writerows(kept)
        os.replace(temporary, path)
        writer = cls.__new__(cls)
        writer.columns = list(columns)
        writer._file = open(path, "a", newline="")
        writer._writer = csv.writer(writer._file)
        return writer, [dict(zip(columns, map(float, row))) for row in kept[1:]]

    def write(self, row):
        self._writer.writerow([f"{row[c]:.10g}" if isinstance(row[c], float) else row[c] for c in self.columns])
        self._file.flush()

    def close(self):
        self._file.close()


def read_history(path):
    """history.csv as a dict of float arrays, one per column."""
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    header, values = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    return {name: values[:, k] for k, name in enumerate(header)}
