"""Files a run writes: scene.toml, history.csv, summary.json and .npz snapshots.

Every file is written atomically (to a temporary name, then renamed), so an interrupted or failed run
never leaves a half-written file and never destroys one already written.
"""

import csv
import itertools
import json
import os
import re
import zipfile
import zlib
from io import StringIO
from pathlib import Path

import numpy as np

SNAPSHOT_FIELDS = ("x", "v", "rho", "S", "eps_p", "sigma_y", "body", "fixed")
EVOLVING_FIELDS = ("x", "v", "rho", "S", "eps_p", "sigma_y")  # what a step changes
SNAPSHOT_NAME = re.compile(r"snapshot_\d{5}\.npz")


def _replacing(path, temporary, write):
    """Call ``write(temporary)``, then rename ``temporary`` to ``path``; on any failure (a full disk,
    a read-only filesystem, Ctrl-C) remove ``temporary``, so that nothing half-written is left, and
    name ``path`` in the error."""
    try:
        write(temporary)
        os.replace(temporary, path)
    except BaseException as error:
        Path(temporary).unlink(missing_ok=True)
        if isinstance(error, OSError):  # named by the file meant, not the temporary one (numpy's name none)
            raise OSError(error.errno, error.strerror, str(path)) from None
        raise


def write_atomic(path, text):
    """Write ``text`` to ``path`` via a temporary file and a rename."""
    path = Path(path)
    _replacing(path, path.with_name(path.name + ".tmp"), lambda temporary: temporary.write_text(text, newline=""))


def save_figure(fig, path):
    """Save a matplotlib figure as PNG atomically."""
    path = Path(path)
    _replacing(path, path.with_name(path.stem + ".tmp.png"), lambda temporary: fig.savefig(temporary, dpi=120))


def write_json(path, data):
    write_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def snapshot_path(directory, index):
    return Path(directory) / f"snapshot_{index:05d}.npz"


def write_npz(path, arrays):
    """Save a dict of arrays as an .npz readable with ``allow_pickle=False``, via a temporary file and a rename."""
    path = Path(path)
    _replacing(path, path.with_name(path.stem + ".tmp.npz"), lambda temporary: np.savez(temporary, **arrays))


def load_npz(path):
    """The arrays of an .npz file as a dict (no pickles); ValueError naming the file if it cannot be
    read as one (missing, truncated, random bytes, a damaged member)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return {key: data[key] for key in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as error:
        raise ValueError(f"'{path}' is not a readable .npz file ({error})") from None


def write_snapshot(path, particles, time, step, run_state=None, state_arrays=None, observer_fields=None):
    """Save the particle state at ``time`` as an .npz readable with ``allow_pickle=False``.

    ``run_state`` (optional) is what a resume needs besides the particles: nested dicts of JSON values
    and NumPy arrays, stored as one JSON text ``run_state`` with its arrays beside it.
    ``state_arrays`` (optional) are the fields of a state file (:func:`sphref.answer_key.state.state_arrays`),
    which make the snapshot one (docs/oracle.md). ``observer_fields`` (optional) are per-particle arrays
    that what watches the run keeps (``viscous_dissipation``, say: :class:`sphref.run.measures.Measures`).
    """
    arrays = {name: getattr(particles, name) for name in SNAPSHOT_FIELDS}
    arrays |= {"time": time, "step": step, "body_names": np.array(particles.body_names)} | (state_arrays or {})
    arrays |= observer_fields or {}
    if run_state is not None:
        resume_arrays = {}
        arrays["run_state"] = np.array(json.dumps(_arrays_out(run_state, "run_state", resume_arrays)))
        arrays |= resume_arrays
    write_npz(path, arrays)


def read_run_state(path):
    """The ``run_state`` stored with a snapshot, or None if it has none; ValueError if the snapshot is damaged."""
    data = load_npz(path)
    if "run_state" not in data:
        return None
    try:
        return _arrays_in(json.loads(str(data["run_state"])), data)
    except (ValueError, KeyError, TypeError, RecursionError) as error:
        raise ValueError(f"'{path}' holds a damaged run_state ({error})") from None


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
    """Load a snapshot as a dict of arrays (no pickles); ValueError if it cannot be read."""
    return load_npz(path)


def list_snapshots(directory):
    """The complete snapshots in ``directory``, in order (never a temporary file a killed run left)."""
    return sorted(path for path in Path(directory).glob("snapshot_*.npz")
                  if SNAPSHOT_NAME.fullmatch(path.name) and path.is_file())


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
        lines, rows = history_prefix(path, columns, n_rows)
        text = StringIO()
        csv.writer(text).writerows(lines)
        write_atomic(path, text.getvalue())
        writer = cls.__new__(cls)
        writer.columns = list(columns)
        writer._file = open(path, "a", newline="")
        writer._writer = csv.writer(writer._file)
        return writer, rows

    def write(self, row):
        try:
            self._writer.writerow([f"{row[c]:.10g}" if isinstance(row[c], float) else row[c] for c in self.columns])
            self._file.flush()
        except OSError as error:  # a full disk: say which file
            raise OSError(error.errno, error.strerror, self._file.name) from None

    def close(self):
        self._file.close()


def history_prefix(path, columns, n_rows):
    """The header and first ``n_rows`` rows of history.csv as text (lists of fields), and those rows as
    dicts of floats; ValueError naming the file if it is missing, has other columns, fewer rows, or
    a row that is not numbers."""
    try:
        with open(path, newline="") as handle:
            lines = list(itertools.islice(csv.reader(handle), n_rows + 1))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise ValueError(f"'{path}' cannot be read ({error})") from None
    if not lines or lines[0] != list(columns):
        raise ValueError(f"'{path}' does not start with the columns this run writes")
    if len(lines) - 1 < n_rows:
        raise ValueError(f"'{path}' holds {len(lines) - 1} rows, not the {n_rows} written before the last snapshot")
    try:
        rows = [dict(zip(columns, map(float, line), strict=True)) for line in lines[1:]]
    except ValueError:
        raise ValueError(f"'{path}' holds a row that is not {len(columns)} numbers") from None
    return lines, rows


def read_history(path):
    """history.csv as a dict of float arrays, one per column."""
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    header, values = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    return {name: values[:, k] for k, name in enumerate(header)}
