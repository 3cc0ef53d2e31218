"""Files a run writes: scene.toml, history.csv, summary.json and .npz snapshots.

Every file is written atomically (to a temporary name, then renamed), so an interrupted or failed run
never leaves a half-written file and never destroys one already written.
"""

import csv
import json
import os
import re
from pathlib import Path

import numpy as np

SNAPSHOT_FIELDS = ("x", "v", "rho", "S", "eps_p", "sigma_y", "body", "fixed")
SNAPSHOT_NAME = re.compile(r"snapshot_\d{5}\.npz")


def write_atomic(path, text):
    """Write ``text`` to ``path`` via a temporary file and a rename."""
    path = Path(path)
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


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


def write_snapshot(path, particles, time, step):
    """Save the particle state at ``time`` as an .npz readable with ``allow_pickle=False``."""
    path = Path(path)
    temporary = path.with_name(path.stem + ".tmp.npz")
    arrays = {name: getattr(particles, name) for name in SNAPSHOT_FIELDS}
    np.savez(temporary, time=time, step=step, body_names=np.array(particles.body_names), **arrays)
    os.replace(temporary, path)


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
