"""The run loop: build particles from a scene, step them to the end time, and let observers watch.

Everything a run records or checks is an observer (:mod:`sphref.run.observers`) with its own share of
summary.json; the loop itself only steps.
"""

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

from sphref.files import io
from sphref.physics.integrator import RateSettings, active_physics, improved_euler_step
from sphref.physics.neighbours import NeighbourList
from sphref.run import observers
from sphref.run.health import FiniteState, Health, Integrity, RunUnstable
from sphref.run.measures import Contact, Measures
from sphref.run.progress import PartTiming, ProgressBar, StepStatistics
from sphref.run.records import History, Snapshots, history_columns
from sphref.run.stopping import Interruption
from sphref.scenes.particles import build_particles


class ResumeError(ValueError):
    """A run directory that cannot be resumed: it has ended by itself, or has no resumable snapshot."""


class SimulationError(RuntimeError):
    """The run could not continue: a NaN or infinity appeared in the state, or a health check
    (:mod:`sphref.run.health`) stopped it."""


@dataclass
class RunResult:
    summary: dict  # the contents of summary.json
    history: dict  # column name -> (rows,) array, the contents of history.csv
    particles: object  # final Particles


def run(scene, out_dir=None, progress=False, interruptible=False, resume=False, parent_pid=None):
    """Run a scene to its end time (or until the projectile has separated, if the scene asks).

    Parameters
    ----------
    scene : sphref.scenes.scene_file.Scene
    out_dir : path or None
        Where to write history.csv, summary.json and snapshots/ (scene.toml and figures are written
        by the CLI). None keeps everything in memory.
    progress : bool
        Show a progress bar over simulated time.
    interruptible : bool
        End the run cleanly on SIGINT or SIGTERM (status "interrupted", the files so far kept and
        summary.json written). Only from the main thread.
    parent_pid : int or None
        With ``interruptible``, also end the run cleanly once this process is no longer the parent
        (how a sweep's workers stop when the sweep is killed outright).
    resume : bool
        Continue the run in ``out_dir`` from its last snapshot, exactly as if it had not stopped:
        the snapshots after it are removed and history.csv is cut back to it (see :func:`resumable`).

    Raises
    ------
    SimulationError
        When a non-finite value appears (status "failed") or a health check stops the run (status
        "unstable"); the files written up to then are kept, and summary.json records why.
    """
    sim = scene.simulation
    p = build_particles(scene)
    settings = RateSettings.from_scene(sim, p)
    neighbours = NeighbourList.for_particles(p, skin=sim.neighbour_skin * p.h)
    if out_dir is not None:
        out_dir = Path(out_dir)
        (out_dir / "snapshots").mkdir(parents=True, exist_ok=True)

    contact = Contact(p, sim) if sim.projectile else None
    history = History(p, out_dir, sim.output_interval, contact, resuming=resume)
    integrity = Integrity(p, sim.snapshot_interval)
    interruption = Interruption(parent_pid) if interruptible else None
    state = observers.RunState(scene=scene, particles=p)
    timing = PartTiming(active_physics(p, settings))

    def run_state():
        return {"t": state.t, "step": state.step, "work": dict(state.work),
                "neighbour_reference": neighbours.reference_positions,
                "observers": {type(o).__name__: o.state() for o in watching}}

    watching = [*([interruption] if interruption else []), FiniteState(), *([contact] if contact else []),
                history, integrity, Health(p, sim, history, integrity), Measures(p),
                StepStatistics(), timing, ProgressBar(sim.end_time, progress),
                Snapshots(out_dir, sim.snapshot_interval, run_state, settings,
                          lambda: {name: array for o in watching for name, array in o.snapshot_fields().items()})]
    # Snapshots is last: it stores the others' state
    if resume:
        _restore(resumable(out_dir), state, neighbours, watching)
    started = []  # each finished however the run ends, so that the signal handlers are put back even
    try:  # when a later observer cannot start (snapshot 0 on a full disk, say)
        for observer in watching:
            observer.start(state)
            started.append(observer)
        while state.t < sim.end_time * (1 - 1e-12) and not any(o.stop_requested(state) for o in watching):
            state.advance(improved_euler_step(p, settings, sim.cfl, neighbours, max_dt=sim.end_time - state.t,
                                              times=timing.times, dt=sim.fixed_dt))
            for observer in watching:
                observer.after_step(state)
    except observers.RunFailed as failure:
        state.error = str(failure)
        status = "unstable" if isinstance(failure, RunUnstable) else "failed"
    else:
        status = "interrupted" if interruption and interruption.received else "completed"
    finally:
        for observer in started:
            observer.finish(state)

    summary = {"scene": scene.name, "status": status, "error": state.error, "time": state.t}
    for observer in watching:
        summary |= observer.summary(state)
    summary = _finite(summary)  # an overflowed energy, say, must not make summary.json invalid JSON
    if out_dir is not None:
        io.write_json(out_dir / "summary.json", summary)
    if state.error:
        raise SimulationError(state.error)
    return RunResult(summary=summary, history=history.history(), particles=p)


def resumable(out_dir):
    """The last snapshot of the run in ``out_dir``, which a resume starts from; raises
    :class:`ResumeError` if the run has ended by itself, or naming the file if its summary.json, a
    snapshot or history.csv (up to the last snapshot) cannot be read."""
    out_dir = Path(out_dir)
    summary_path = out_dir / "summary.json"
    if summary_path.exists():
        try:
            summary = json.loads(summary_path.read_text())
        except (OSError, UnicodeDecodeError, ValueError, RecursionError) as error:
            raise ResumeError(f"'{summary_path}' is damaged ({error.__class__.__name__}): it cannot be resumed") from None
        if not isinstance(summary, dict):
            raise ResumeError(f"'{summary_path}' is damaged (not a JSON object): it cannot be resumed")
        if summary.get("status") != "interrupted":
            raise ResumeError(f"'{out_dir}' holds a run that ended by itself (status {summary.get('status')}): "
                              "nothing to resume")
    snapshots = io.list_snapshots(out_dir / "snapshots")
    if not snapshots:
        raise ResumeError(f"'{out_dir}' has no snapshot to resume from")
    last = snapshots[-1]
    try:
        for earlier in snapshots[:-1]:  # kept by the resumed run, and drawn in its figures
            io.read_snapshot(earlier)
        saved, run_state = io.read_snapshot(last), io.read_run_state(last)
        if run_state is None or not all(name in saved for name in (*io.EVOLVING_FIELDS, "body_names")):
            raise ValueError(f"'{last}' is not a snapshot a run can resume from")
        columns = history_columns([str(name) for name in saved["body_names"]])
        io.history_prefix(out_dir / "history.csv", columns, run_state["observers"]["History"]["rows"])
    except (ValueError, KeyError, TypeError) as error:
        message = str(error) if isinstance(error, ValueError) else f"'{last}' holds a damaged run_state"
        raise ResumeError(f"{message}: it cannot be resumed") from None
    return last


def scene_record(scene):
    """What a run's directory keeps of its scene from the start: the resolved scene and the hash of
    its TOML text, so that a resume can tell that scene.toml was edited (:func:`check_same_scene`)."""
    return {"scene_sha256": _sha256(scene.to_toml()), "scene": scene.to_dict()}


def check_same_scene(record, scene, path):
    """Raise :class:`ResumeError` naming the first changed key unless ``scene`` (read from the run's
    ``path``) is the one ``record`` (:func:`scene_record`) kept when the run began."""
    if record.get("scene_sha256") == _sha256(scene.to_toml()):
        return
    began, now = _flattened(record.get("scene")), _flattened(scene.to_dict())
    changed = next((f"{key}: {began.get(key, 'absent')!r} then, {now.get(key, 'absent')!r} now"
                    for key in sorted(began.keys() | now.keys()) if began.get(key) != now.get(key)),
                   "its record of the scene is damaged")
    raise ResumeError(f"'{path}' is not the scene the run began with ({changed}): a resume continues that "
                      "scene exactly; start a new run for the edited one")


def _sha256(text):
    return hashlib.sha256(text.encode()).hexdigest()


def _flattened(table, prefix=""):
    """A nested dict as {dotted key: value}; anything else as no keys."""
    if not isinstance(table, dict):
        return {}
    flat = {}
    for key, value in table.items():
        if isinstance(value, dict):
            flat |= _flattened(value, f"{prefix}{key}.")
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def _restore(snapshot_path, state, neighbours, watching):
    """Put the particles, the clock, the work, the neighbour list and every observer back as they were
    when ``snapshot_path`` was written."""
    saved, run_state = io.read_snapshot(snapshot_path), io.read_run_state(snapshot_path)
    p = state.particles
    for name in io.EVOLVING_FIELDS:
        getattr(p, name)[...] = saved[name]
    state.t, state.step, state.work = run_state["t"], run_state["step"], dict(run_state["work"])
    neighbours.restore(run_state["neighbour_reference"])
    stored = run_state["observers"]
    for observer in watching:
        if type(observer).__name__ in stored:  # the interruption handler, say, may not have been there
            observer.restore(stored[type(observer).__name__])
        observer.restore_fields(saved)


def _finite(value):
    """Replace non-finite floats with None so that summary.json is always valid JSON."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
