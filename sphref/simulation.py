"""The run loop: build particles from a scene, step to the end time, record history and snapshots."""

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sphref import diagnostics, io
from sphref.integrator import RateSettings, improved_euler_step
from sphref.neighbours import NeighbourList
from sphref.particles import build_particles


class SimulationError(RuntimeError):
    """The run could not continue: a NaN or infinity appeared in the state."""


@dataclass
class RunResult:
    summary: dict  # the contents of summary.json
    history: dict  # column name -> (rows,) array, the contents of history.csv
    particles: object  # final Particles


def _history_columns(body_names):
    columns = ["time", "step", "dt", "kinetic", "elastic", "plastic_work", "viscous_work",
               "artificial_stress_work", "residual", "contact"]
    for name in body_names:
        columns += [f"vx_{name}", f"vy_{name}", f"max_eps_p_{name}"]
    return columns


def _first_bad_particle(p):
    bad = ~(np.isfinite(p.x).all(axis=1) & np.isfinite(p.v).all(axis=1) & np.isfinite(p.rho)
            & np.isfinite(p.S).all(axis=(1, 2)))
    return int(np.flatnonzero(bad)[0]) if bad.any() else None


class _Recorder:
    """Collects history rows and energy totals; writes them to files when given a directory."""

    def __init__(self, particles, out_dir):
        self.columns = _history_columns(particles.body_names)
        self.rows = []
        self.writer = io.HistoryWriter(out_dir / "history.csv", self.columns) if out_dir else None
        self.out_dir = out_dir
        self.snapshots = 0
        self.initial_energy = diagnostics.kinetic_energy(particles) + diagnostics.elastic_energy(particles)

    def row(self, p, t, step, dt, work, contact):
        kinetic, elastic = diagnostics.kinetic_energy(p), diagnostics.elastic_energy(p)
        residual = (self.initial_energy + work["artificial_stress_work"] - kinetic - elastic
                    - work["plastic_work"] - work["viscous_work"])
        row = dict(time=t, step=step, dt=dt, kinetic=kinetic, elastic=elastic, **work, residual=residual,
                   contact=int(contact))
        for name in p.body_names:
            mask = p.body_mask(name)
            velocity = diagnostics.centre_of_mass_velocity(p, mask)
            row[f"vx_{name}"], row[f"vy_{name}"] = float(velocity[0]), float(velocity[1])
            row[f"max_eps_p_{name}"] = diagnostics.max_plastic_strain(p, mask)
        self.rows.append(row)
        if self.writer:
            self.writer.write(row)
        return row

    def snapshot(self, p, t, step):
        if self.out_dir:
            io.write_snapshot(io.snapshot_path(self.out_dir / "snapshots", self.snapshots), p, t, step)
        self.snapshots += 1

    def history(self):
        return {c: np.array([r[c] for r in self.rows], dtype=float) for c in self.columns}

    def close(self):
        if self.writer:
            self.writer.close()


def run(scene, out_dir=None, progress=False):
    """Run a scene to its end time (or until the projectile has separated, if the scene asks).

    Parameters
    ----------
    scene : sphref.scene.Scene
    out_dir : path or None
        Where to write history.csv, summary.json and snapshots/ (scene.toml and figures are written
        by the CLI). None keeps everything in memory.
    progress : bool
        Show a progress bar over simulated time.

    Raises
    ------
    SimulationError
        When a non-finite value appears; the files written up to then are kept, and summary.json
        records the failure.
    """
    sim = scene.simulation
    p = build_particles(scene)
    settings = RateSettings.from_scene(sim, p)
    neighbours = NeighbourList(p.h, p.body, skin=sim.neighbour_skin * p.h)
    if out_dir is not None:
        out_dir = Path(out_dir)
        (out_dir / "snapshots").mkdir(parents=True, exist_ok=True)
    recorder = _Recorder(p, out_dir)

    projectile_id = p.body_names.index(sim.projectile) if sim.projectile else None
    projectile_mask = p.body == projectile_id if sim.projectile else None
    v_initial = diagnostics.centre_of_mass_velocity(p, projectile_mask) if sim.projectile else None

    t, step = 0.0, 0
    work = {"plastic_work": 0.0, "viscous_work": 0.0, "artificial_stress_work": 0.0}
    dt_min, dt_max, last_dt = math.inf, 0.0, 0.0
    first_contact = last_contact = None
    contact = False
    next_output, next_snapshot = 0.0, 0.0
    error = None
    bar = tqdm(total=round(sim.end_time * 1e3, 6), unit="ms", disable=not progress, mininterval=1.0,
               bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} ms simulated [{elapsed}<{remaining}]")
    start = time.perf_counter()
    try:
        while True:
            if t >= next_output - 1e-15:
                recorder.row(p, t, step, last_dt, work, contact)
                next_output += sim.output_interval
            if t >= next_snapshot - 1e-15:
                recorder.snapshot(p, t, step)
                next_snapshot += sim.snapshot_interval
            if t >= sim.end_time * (1 - 1e-12):
                break
            if (sim.stop_when_separated and last_contact is not None and not contact
                    and t - last_contact >= sim.separation_hold
                    and np.dot(diagnostics.centre_of_mass_velocity(p, projectile_mask), v_initial) < 0):
                break  # out of contact for the hold time and moving back: it will not meet the wall again
            record = improved_euler_step(p, settings, sim.cfl, neighbours, max_dt=sim.end_time - t)
            if sim.projectile:
                contact = diagnostics.in_contact(record.rates.pairs, projectile_id, p.body)
                if contact:
                    first_contact = t if first_contact is None else first_contact
                    last_contact = t + record.dt
            t += record.dt
            step += 1
            for key in work:
                work[key] += getattr(record, key)
            last_dt = record.dt
            dt_min, dt_max = min(dt_min, last_dt), max(dt_max, last_dt)
            bar.update(record.dt * 1e3)
            bad = _first_bad_particle(p)
            if bad is not None:
                error = (f"non-finite state at step {step} (t = {t:.6g} s) in particle {bad} "
                         f"of body '{p.body_names[p.body[bad]]}'")
                break
        if not error and recorder.rows[-1]["time"] != t:
            recorder.row(p, t, step, last_dt, work, contact)  # the final state is always in the history
    finally:
        bar.close()
        recorder.close()
    wall_time = time.perf_counter() - start

    final_row = recorder.rows[-1]
    summary = {
        "scene": scene.name,
        "status": "failed" if error else "completed",
        "error": error,
        "time": t,
        "n_particles": p.n,
        "n_steps": step,
        "dt_min": dt_min if step else None,
        "dt_max": dt_max if step else None,
        "wall_time_s": wall_time,
        "us_per_particle_step": wall_time / max(step, 1) / p.n * 1e6,
        "max_plastic_strain": {"overall": float(p.eps_p.max(initial=0.0))}
        | {name: diagnostics.max_plastic_strain(p, p.body_mask(name)) for name in p.body_names},
        "energy": {
            "initial": recorder.initial_energy,
            "kinetic": final_row["kinetic"],
            "elastic": final_row["elastic"],
            "plastic_work": final_row["plastic_work"],
            "viscous_work": final_row["viscous_work"],
            "artificial_stress_work": final_row["artificial_stress_work"],
            "residual": final_row["residual"],
            "residual_fraction": final_row["residual"] / recorder.initial_energy if recorder.initial_energy else None,
        },
    }
    if sim.projectile:
        separated = bool(last_contact is not None and not contact and t - last_contact >= sim.separation_hold)
        v_final = diagnostics.centre_of_mass_velocity(p, projectile_mask)
        summary |= {
            "projectile": sim.projectile,
            "separated": separated,
            "rebounded": bool(np.dot(v_final, v_initial) < 0),  # False: it went on through the wall
            "coefficient_of_restitution": diagnostics.coefficient_of_restitution(v_initial, v_final) if separated else None,
            "projectile_velocity_initial": v_initial.tolist(),
            "projectile_velocity_final": v_final.tolist(),
            "first_contact_time": first_contact,
            "last_contact_time": last_contact,
        }
    if error:
        summary = _finite(summary)
    if out_dir is not None:
        io.write_json(out_dir / "summary.json", summary)
    if error:
        raise SimulationError(error)
    return RunResult(summary=summary, history=recorder.history(), particles=p)


def _finite(value):
    """Replace non-finite floats with None so that a failed run's summary is still valid JSON."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
