"""The observer protocol of a run: each observer watches the steps for one concern and owns its share of
summary.json.

The run loop (:func:`sphref.run.simulation.run`) only steps the particles; everything else a run does,
recording the history, writing snapshots, tracking contact and separation, checking that the state
is finite and that bodies hold together, timing, is an observer with the same five hooks:

- ``start(run)``: at t = 0, before the first step;
- ``stop_requested(run)``: before each step; True ends the run normally;
- ``after_step(run)``: after each step; raising :class:`RunFailed` ends the run as failed, and the
  observers after the one that raised do not see that step;
- ``finish(run)``: once at the end, also after a failure (``run.error`` is then set);
- ``summary(run)``: a dict merged into summary.json;
- ``state()`` and ``restore(state)``: what the observer has gathered so far, as a dict of JSON values
  and NumPy arrays, stored in every snapshot so that ``sphref run --resume`` continues a run exactly.

The observers themselves live by concern: :mod:`sphref.run.records` (history.csv and the energy ledger,
snapshots), :mod:`sphref.run.measures` (contact and restitution, the per-body measures),
:mod:`sphref.run.health` (a finite state, bodies in one piece, the health checks),
:mod:`sphref.run.progress` (progress bar, step statistics, time per part) and
:mod:`sphref.run.stopping` (Ctrl-C and SIGTERM).
"""

from dataclasses import dataclass, field

WORK_TERMS = ("plastic_work", "viscous_work", "artificial_stress_work", "hourglass_work")


class RunFailed(RuntimeError):
    """Raised by an observer when the run cannot go on; its message names the problem."""


@dataclass


class RunState:
    """What the observers see: the particles, the clock and the work done so far."""

    scene: object
    particles: object
    t: float = 0.0
    step: int = 0
    record: object = None  # StepRecord of the last step (None before the first)
    work: dict = field(default_factory=lambda: dict.fromkeys(WORK_TERMS, 0.0))
    error: str | None = None

    def advance(self, record):
        self.record = record
        self.t += record.dt
        self.step += 1
        for key in WORK_TERMS:
            self.work[key] += getattr(record, key)


class Observer:
    """Base class: every hook does nothing."""

    def start(self, run):
        pass

    def stop_requested(self, run):
        return False

    def after_step(self, run):
        pass

    def finish(self, run):
        pass

    def summary(self, run):
        return {}

    def state(self):
        return {}

    def restore(self, state):
        pass

    def snapshot_fields(self):
        """Per-particle arrays, by name, that every snapshot holds beside the particles' own fields."""
        return {}

    def restore_fields(self, snapshot):
        """Take back this observer's :meth:`snapshot_fields` from the arrays of the snapshot a run resumes from."""


class Periodic(Observer):
    """An observer that acts at t = 0, interval, 2 interval, ... (each at the first step at or after it)."""

    def __init__(self, interval):
        self.interval, self.next = interval, 0.0

    def act(self, run):
        raise NotImplementedError

    def _act_if_due(self, run):
        if run.t >= self.next - 1e-15:
            self.next += self.interval
            self.act(run)

    def start(self, run):
        self._act_if_due(run)

    def after_step(self, run):
        self._act_if_due(run)

    def state(self):
        return {"next": self.next}

    def restore(self, state):
        self.next = state["next"]
