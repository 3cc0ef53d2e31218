"""What a run writes as it goes: history.csv (with the energy ledger of summary.json) and the snapshots."""

import numpy as np

from sphref.answer_key.state import state_arrays
from sphref.files import io
from sphref.run import diagnostics
from sphref.run.observers import WORK_TERMS, Periodic


def history_columns(body_names):
    columns = ["time", "step", "dt", "kinetic", "elastic", *WORK_TERMS, "residual", "contact"]
    for name in body_names:
        columns += [f"vx_{name}", f"vy_{name}", f"max_eps_p_{name}"]
    return columns


class History(Periodic):
    """history.csv rows at every output interval and at the end; owns the energy ledger of the summary."""

    def __init__(self, particles, out_dir, interval, contact=None, resuming=False):
        super().__init__(interval)
        self.columns = history_columns(particles.body_names)
        self.rows = []
        self.path = out_dir / "history.csv" if out_dir else None
        # a resumed run keeps the rows already written; restore() opens the file after them
        self.writer = io.HistoryWriter(self.path, self.columns) if self.path and not resuming else None
        self.contact = contact
        self.initial_energy = diagnostics.kinetic_energy(particles) + diagnostics.elastic_energy(particles)

    def act(self, run):
        p, work = run.particles, run.work
        kinetic, elastic = diagnostics.kinetic_energy(p), diagnostics.elastic_energy(p)
        residual = (self.initial_energy + work["artificial_stress_work"] + work["hourglass_work"] - kinetic - elastic
                    - work["plastic_work"] - work["viscous_work"])
        row = dict(time=run.t, step=run.step, dt=run.record.dt if run.record else 0.0, kinetic=kinetic,
                   elastic=elastic, **work, residual=residual,
                   contact=int(self.contact.in_contact if self.contact else False))
        for name in p.body_names:
            mask = p.body_mask(name)
            velocity = diagnostics.centre_of_mass_velocity(p, mask)
            row[f"vx_{name}"], row[f"vy_{name}"] = float(velocity[0]), float(velocity[1])
            row[f"max_eps_p_{name}"] = diagnostics.max_plastic_strain(p, mask)
        self.rows.append(row)
        if self.writer:
            self.writer.write(row)

    def finish(self, run):
        if run.error is None and self.rows[-1]["time"] != run.t:
            self.act(run)  # the final state is always in the history
        if self.writer:
            self.writer.close()

    def history(self):
        return {c: np.array([r[c] for r in self.rows], dtype=float) for c in self.columns}

    def state(self):
        return super().state() | {"rows": len(self.rows)}

    def restore(self, state):
        super().restore(state)
        if self.path:
            self.writer, self.rows = io.HistoryWriter.resume(self.path, self.columns, state["rows"])

    def summary(self, run):
        final = self.rows[-1]
        return {"energy": {
            "initial": self.initial_energy,
            **{key: final[key] for key in ("kinetic", "elastic", *WORK_TERMS, "residual")},
            "residual_fraction": final["residual"] / self.initial_energy if self.initial_energy else None,
        }}


class Snapshots(Periodic):
    """An .npz snapshot of the state at every snapshot interval, from t = 0, with the run's state
    (``run_state()``: the clock, the work done and every observer's state) for a resume. Each is also
    a state file (:mod:`sphref.answer_key.state`) of the run's ``settings``. It must be the last observer, so
    that the state it stores is that after every other has seen the step."""

    def __init__(self, out_dir, interval, run_state, settings, observer_fields):
        super().__init__(interval)
        self.directory = out_dir / "snapshots" if out_dir else None
        self.run_state = run_state
        self.settings = settings
        self.observer_fields = observer_fields  # () -> the other observers' snapshot_fields, merged
        self.count = 0

    def act(self, run):
        self.count += 1
        if self.directory:
            io.write_snapshot(io.snapshot_path(self.directory, self.count - 1), run.particles, run.t, run.step,
                              run_state=self.run_state(), state_arrays=state_arrays(run.particles, self.settings),
                              observer_fields=self.observer_fields())

    def state(self):
        return super().state() | {"count": self.count}

    def restore(self, state):
        super().restore(state)
        self.count = state["count"]
        for path in io.list_snapshots(self.directory)[self.count:]:
            path.unlink()  # written after the snapshot the run resumes from
