"""What a run measures for summary.json: the projectile's contact, rebound and restitution, and each body's
plastic strain, dissipation, displacement, peak stress, final shape and the energy left ringing in it."""

import math

import numpy as np

from sphref.physics.plasticity import von_mises_stress
from sphref.run import diagnostics
from sphref.run.observers import Observer


class Contact(Observer):
    """Contact of the projectile with the other bodies, its separation, rebound and restitution.

    With ``simulation.stop_when_separated`` it ends the run once the projectile has been out of
    contact for ``simulation.separation_hold`` and is moving back: it will not meet the wall again.
    """

    def __init__(self, particles, simulation):
        self.sim = simulation
        self.body_id = particles.body_names.index(simulation.projectile)
        self.mask = particles.body == self.body_id
        self.v_initial = diagnostics.centre_of_mass_velocity(particles, self.mask)
        self.in_contact = False
        self.first_contact = self.last_contact = self.turned_back = None

    def state(self):
        return {key: getattr(self, key) for key in ("in_contact", "first_contact", "last_contact", "turned_back")}

    def restore(self, state):
        self.__dict__.update(state)

    def _velocity(self, run):
        return diagnostics.centre_of_mass_velocity(run.particles, self.mask)

    def _separated(self, run):
        return (self.last_contact is not None and not self.in_contact
                and run.t - self.last_contact >= self.sim.separation_hold)

    def after_step(self, run):
        t_start = run.t - run.record.dt  # the rates, hence the pairs, are those at the start of the step
        self.in_contact = diagnostics.in_contact(run.record.rates.contact_pairs, self.body_id, run.particles.body)
        if self.in_contact:
            self.first_contact = t_start if self.first_contact is None else self.first_contact
            self.last_contact = run.t
        if self.turned_back is None and self.first_contact is not None and self._velocity(run) @ self.v_initial <= 0:
            self.turned_back = run.t

    def stop_requested(self, run):
        return (self.sim.stop_when_separated and self._separated(run)
                and self._velocity(run) @ self.v_initial < 0)

    def summary(self, run):
        separated = self._separated(run)
        v_final = self._velocity(run)
        speed = math.hypot(*self.v_initial)  # free of overflow, unlike v @ v
        rebounded = bool(speed > 0 and v_final @ (self.v_initial / speed) < 0)  # False: it went on through the wall
        if not speed > 0:
            no_cor = "the projectile had no initial speed"
        elif not separated:
            no_cor = "the projectile has not separated"
        elif not rebounded:
            no_cor = "the projectile did not rebound: it went on through"
        else:
            no_cor = None
        return {
            "projectile": self.sim.projectile,
            "separated": bool(separated),
            "rebounded": rebounded,
            "coefficient_of_restitution":
                None if no_cor else diagnostics.coefficient_of_restitution(self.v_initial, v_final),
            "no_restitution_because": no_cor,
            "projectile_velocity_initial": self.v_initial.tolist(),
            "projectile_velocity_final": v_final.tolist(),
            "first_contact_time": self.first_contact,
            "last_contact_time": self.last_contact,
            "turn_back_time": self.turned_back,
        }


class Measures(Observer):
    """Measures of each body that, unlike the maximum plastic strain, converge under refinement.

    Per body: the plastically dissipated energy; the plastic strain reached or exceeded by 1 % and
    by 5 % of the body's mass; the mass-weighted mean plastic strain; the peak displacement of any of
    its particles from where it started (for the wall, its peak deflection); and the peak von Mises
    stress each particle has carried, as its maximum and as the value exceeded by 1 % and 5 % of the
    mass. In an elastic run the last are the yield stresses at which the body would first yield
    anywhere, and over 1 % or 5 % of its area. Fixed particles hold the boundary condition and are
    left out. For a body that starts moving, its final shape as a Taylor test measures it
    (:func:`sphref.run.diagnostics.length_and_radius`): its length along the direction it moved in at the
    start, and its largest radius about the line along that direction through its starting centre of mass.

    Where the artificial viscosity's work (``energy.viscous_work``) is done: per body, on the pairs
    inside it, its clamp particles included (``viscous_dissipation``), and, beside the measures, on the
    pairs between bodies (``viscous_work_between_bodies``); the three add up to ``viscous_work``. Every
    snapshot maps the first by particle (``viscous_dissipation``, J: each particle's half of the work on
    the pairs inside its body, from the start), so that where and when the numerics take energy can be
    seen, and differences of two snapshots give it over an interval. And
    what the body holds at the end beyond its rigid motion (``vibration_energy``,
    :func:`sphref.run.diagnostics.vibration_energy`): after two elastic bodies have parted, the energy
    left ringing in them, which the continuum keeps and Pi_ab turns into heat.
    """

    def __init__(self, particles):
        self.x0 = particles.x.copy()
        self.impact_axis = {}
        for name in particles.body_names:
            mask = particles.body_mask(name)
            velocity = diagnostics.centre_of_mass_velocity(particles, mask)
            speed = float(np.linalg.norm(velocity))
            if speed > 0:
                centre = particles.m[mask] @ particles.x[mask] / particles.m[mask].sum()
                self.impact_axis[name] = (centre, velocity / speed)
        self.names = particles.body_names
        self.free = {name: particles.body_mask(name) & ~particles.fixed for name in self.names}
        self.dissipated = dict.fromkeys(self.names, 0.0)
        self.whole = {name: particles.body_mask(name) for name in self.names}
        self.viscous = dict.fromkeys(self.names, 0.0)  # Pi_ab's work on the pairs inside each body
        self.viscous_between = 0.0  # and on the pairs between bodies
        self.viscous_of_particle = np.zeros(particles.n)  # each particle's share of the pairs inside its body
        self.peak_displacement = dict.fromkeys(self.names, 0.0)
        self.peak_von_mises = np.zeros(particles.n)

    def state(self):
        return {"dissipated": self.dissipated, "peak_displacement": self.peak_displacement,
                "peak_von_mises": self.peak_von_mises, "viscous": self.viscous, "viscous_between": self.viscous_between}

    def restore(self, state):
        self.dissipated, self.peak_displacement = state["dissipated"], state["peak_displacement"]
        self.peak_von_mises = state["peak_von_mises"].copy()
        # None: the run was started by a sphref that did not book them
        self.viscous, self.viscous_between = state.get("viscous"), state.get("viscous_between")

    def after_step(self, run):
        p = run.particles
        displacement = np.sqrt(np.einsum("nk,nk->n", p.x - self.x0, p.x - self.x0))
        np.maximum(self.peak_von_mises, von_mises_stress(p.S), out=self.peak_von_mises)
        for name, free in self.free.items():
            self.dissipated[name] += float(run.record.plastic_dissipation[free].sum())
            self.peak_displacement[name] = max(self.peak_displacement[name], float(displacement[free].max(initial=0.0)))
        record = run.record
        if self.viscous is not None and record.viscous_dissipation is not None:
            for name, whole in self.whole.items():
                self.viscous[name] += float(record.viscous_dissipation[whole].sum())
            self.viscous_between += record.viscous_work_between_bodies
        if self.viscous_of_particle is not None and record.viscous_dissipation is not None:
            self.viscous_of_particle += record.viscous_dissipation

    def snapshot_fields(self):
        return {} if self.viscous_of_particle is None else {"viscous_dissipation": self.viscous_of_particle}

    def restore_fields(self, snapshot):
        # absent from a snapshot of a sphref that did not book it: the map is then not continued
        booked = snapshot.get("viscous_dissipation")
        self.viscous_of_particle = None if booked is None else booked.copy()

    def summary(self, run):
        p = run.particles
        measures = {}
        for name, free in self.free.items():
            eps_p, peak_stress, m = p.eps_p[free], self.peak_von_mises[free], p.m[free]
            measures[name] = {
                "plastic_dissipation": self.dissipated[name],
                "plastic_strain_exceeded_by_1_percent": diagnostics.exceeded_by_mass_fraction(eps_p, m, 0.01),
                "plastic_strain_exceeded_by_5_percent": diagnostics.exceeded_by_mass_fraction(eps_p, m, 0.05),
                "mean_plastic_strain": diagnostics.mean_plastic_strain(eps_p, m),
                "peak_displacement": self.peak_displacement[name],
                "peak_von_mises_stress": float(peak_stress.max(initial=0.0)),
                "peak_von_mises_stress_exceeded_by_1_percent": diagnostics.exceeded_by_mass_fraction(peak_stress, m, 0.01),
                "peak_von_mises_stress_exceeded_by_5_percent": diagnostics.exceeded_by_mass_fraction(peak_stress, m, 0.05),
                "final_length": None, "mushroom_radius": None,
                "viscous_dissipation": None if self.viscous is None else self.viscous[name],
                "vibration_energy": diagnostics.vibration_energy(p, self.whole[name]),
            }
            if name in self.impact_axis:
                centre, direction = self.impact_axis[name]
                measures[name]["final_length"], measures[name]["mushroom_radius"] = diagnostics.length_and_radius(
                    p.x[free], centre, direction, p.dx)
        max_strain = {name: diagnostics.max_plastic_strain(p, p.body_mask(name)) for name in self.names}
        return {"max_plastic_strain": {"overall": float(p.eps_p.max(initial=0.0))} | max_strain,
                "measures": measures,
                "viscous_work_between_bodies": self.viscous_between}
