"""The SPH solution process of Cleary (2009) Sec. 2.3: rates, time step and Improved Euler step.

One force evaluation (:func:`evaluate_rates`) is the ordered list of Sec. 2.3: density and deviatoric
stress are given (by the integrator, from Eqs. (3) and (7)); Eq. (10) gives the pressure; the
plasticity limiting of Eqs. (12)-(16) has already been applied to S by the integrator; Eq. (5) forms
sigma; Eq. (6) gives the acceleration; Eqs. (3) and (7)-(9) give the rates of density and S.

The integrator is the second-order Improved Euler predictor-corrector (Heun's method). Plasticity
inside it follows docs/modelling.md, decision 7: the predicted S is returned to the yield surface provisionally
(the plastic history is not touched), and eps_p and sigma_y are committed once per step, from the
corrected S. Every stored S is therefore on or inside the yield surface.
"""

import itertools
from dataclasses import dataclass

import numpy as np

from sphref.physics import equations, total_lagrangian
from sphref.physics.kernel import kernel
from sphref.physics.neighbours import Pairs, global_index
from sphref.physics.plasticity import plastic_work, radial_return
from sphref.physics.timing import NO_TIMING


VISCOSITY_SWITCH_OF = {"paper": None, "balsara": "balsara", "reconstructed": None}
"""simulation.viscosity -> the limiter of Pi_ab it applies: "paper" is Cleary (2009)'s constant alpha and beta;
"reconstructed" applies none but takes Pi_ab of the reconstructed approach rate
(:func:`sphref.physics.equations.reconstructed_approach`)."""


@dataclass(frozen=True)
class RateSettings:
    """The constants of a force evaluation, taken from a scene's [simulation] table."""

    alpha: float  # linear artificial viscosity coefficient
    beta: float  # quadratic artificial viscosity coefficient
    gravity: np.ndarray | None  # body force g, (d,); None: none
    artificial_stress_epsilon: float | None  # Gray et al. (2001) epsilon; None: no artificial stress
    artificial_stress_exponent: float  # n in f_ab^n
    W_dx: float  # W(dx, h), the denominator of f_ab
    reference: total_lagrangian.ReferenceConfiguration | None = None  # of the total-Lagrangian bodies, if any
    skip_inactive_physics: bool = True  # leave out the terms that are identically zero (see active_physics)
    viscosity_switch: str | None = None  # a limiter of Pi_ab, a key of equations.VISCOSITY_SWITCHES; None: the paper's
    viscosity_reconstructed: bool = False  # Pi_ab of the reconstructed approach rate (simulation.viscosity = "reconstructed")

    @classmethod
    def from_scene(cls, simulation, particles):
        reference = total_lagrangian_reference(particles, simulation.hourglass_coefficient)
        gravity = np.asarray(simulation.gravity, dtype=float)
        skip = simulation.skip_inactive_physics
        return cls(
            alpha=simulation.alpha,
            beta=simulation.beta,
            gravity=None if skip and not gravity.any() else gravity,
            artificial_stress_epsilon=simulation.artificial_stress_epsilon if simulation.artificial_stress else None,
            artificial_stress_exponent=simulation.artificial_stress_exponent,
            W_dx=float(kernel(particles.dx, particles.h, particles.dim)),
            reference=reference,
            skip_inactive_physics=skip,
            viscosity_switch=VISCOSITY_SWITCH_OF[simulation.viscosity],
            viscosity_reconstructed=simulation.viscosity == "reconstructed",
        )

    @property
    def viscosity(self):
        """Whether Pi_ab is computed: it is identically zero when alpha = beta = 0."""
        return not self.skip_inactive_physics or self.alpha != 0.0 or self.beta != 0.0


def total_lagrangian_reference(particles, hourglass_coefficient):
    """The reference configuration of the particles' total-Lagrangian bodies at their current positions,
    or None if there are none; the hourglass force is scaled by E = 9KG / (3K + G) with K = rho_0 c_0^2."""
    p = particles
    if p.total_lagrangian is None or not p.total_lagrangian.any():
        return None
    K = p.rho0 * p.c0**2
    return total_lagrangian.ReferenceConfiguration.build(p, p.total_lagrangian, youngs_modulus=9 * K * p.G / (3 * K + p.G),
                                                         hourglass_coefficient=hourglass_coefficient)


def active_physics(particles, settings):
    """The physics a run models, for summary.json: the terms that are not identically zero.

    With ``settings.skip_inactive_physics`` (the default) the others are left out of every step: the
    return mapping for particles that cannot yield, Pi_ab when alpha = beta = 0, gravity when g = 0,
    and the artificial stress for pairs with neither member in tension (for every pair while nothing
    is in tension) and for the particles of total-Lagrangian bodies, whose pairs never carry it. Contact pairs exist only
    between bodies, so a one-body scene has none to treat. Leaving a zero term out changes no
    result beyond round-off (tests/test_active_physics.py).
    """
    p = particles
    names = [str(name) for name in p.body_names]
    bodies_where = lambda mask: [names[b] for b in np.unique(p.body[mask])]  # noqa: E731
    return {
        "plasticity": bodies_where(p.plastic),
        "contact": len(np.unique(p.body)) > 1,
        "artificial_viscosity": settings.alpha != 0.0 or settings.beta != 0.0,
        "artificial_stress": settings.artificial_stress_epsilon is not None,
        "gravity": settings.gravity is not None and bool(np.any(settings.gravity)),
        "total_lagrangian": [] if settings.reference is None else bodies_where(settings.reference.members),
        "skip_inactive_physics": settings.skip_inactive_physics,
    }


@dataclass
class Rates:
    """Time derivatives of the state at one instant, and what was computed on the way."""

    dvdt: np.ndarray  # (N, d) acceleration, Eq. (6)
    drhodt: np.ndarray  # (N,) density rate, Eq. (3)
    dSdt: np.ndarray  # (N, 3, 3) deviatoric stress rate, Eq. (7)
    viscous_power: float  # rate of kinetic energy removed by Pi_ab (>= 0)
    artificial_stress_power: float  # rate of work done on the particles by the artificial stress
    contact_pairs: np.ndarray  # (2, C) the particles of each pair of different bodies closer than 2h
    viscous_power_inside: np.ndarray | None = None  # (N,) viscous_power's share of each particle, from the
    # pairs inside its body (half of each pair's); None when there is no viscosity
    viscous_power_between_bodies: float = 0.0  # the share of the pairs between bodies
    hourglass_power: float = 0.0  # rate of work done by the hourglass control of total-Lagrangian bodies
    L: np.ndarray | None = None  # (N, 3, 3) velocity gradient, the input of Eqs. (8)-(9)
    viscosity_switch: np.ndarray | None = None  # (N,) the limiter f of Pi_ab; None: the paper's Pi_ab, f = 1
    viscosity_gradient: np.ndarray | None = None  # (N, 3, 3) corrected L of the reconstructed viscosity; None: not used


def artificial_stress(particles, sigma, rho, settings):
    """Gray et al.'s artificial stress R (:func:`sphref.physics.equations.artificial_stress`) of every particle,
    or None where ``skip_inactive_physics`` finds it zero everywhere (nothing in tension).

    It enters only pairs of one updated-Lagrangian body (pairs between bodies carry none, and the pairs
    inside a total-Lagrangian body are not in the neighbour list), so with ``skip_inactive_physics``
    it is left zero inside total-Lagrangian bodies: in the 3-D projectile-wall scene that is 10 % of a step.
    """
    p, epsilon = particles, settings.artificial_stress_epsilon
    if settings.reference is None or not settings.skip_inactive_physics:
        R = equations.artificial_stress(sigma, rho, epsilon, p.dim)
    else:
        outside = ~settings.reference.members
        R = np.zeros((p.n, p.dim, p.dim))
        R[outside] = equations.artificial_stress(sigma[outside], rho[outside], epsilon, p.dim)
    if settings.skip_inactive_physics and not R.any():
        return None  # nothing is in tension: the artificial stress is zero on every pair
    return R


@dataclass
class PairSums:
    """The pair sums of one force evaluation over a list of pairs: Eqs. (3) and (6), the velocity gradient
    and the energy ledger's powers (:func:`pair_sums`)."""

    dvdt: np.ndarray  # (n, d)
    drhodt: np.ndarray  # (n,)
    L: np.ndarray  # (n, 3, 3)
    viscous_power: float
    artificial_stress_power: float
    contact_pairs: np.ndarray  # (2, C), counted among the pairs' rows
    viscous_power_inside: np.ndarray | None = None  # (n,) each row particle's share from pairs inside its body
    viscous_power_between_bodies: float = 0.0


def pair_sums(pairs, m, c0, h, v, rho, sigma, P, R, settings, times=NO_TIMING, switch=None, L=None,
              viscosity_gradient=None):
    """Eqs. (3) and (6), the velocity gradient and the powers of the viscosity and the artificial stress
    over ``pairs``; every per-particle argument is that of the pairs' rows (``pairs.rows``).

    ``R`` is the artificial stress of :func:`sphref.physics.equations.artificial_stress`, or None when it is off;
    ``switch`` the viscosity limiter of every particle of the rows, or None for the paper's Pi_ab; ``L``
    the velocity gradient of these pairs if it is known already (it is not computed again).
    """
    with times.part("pressure and stress, Eqs. (5), (10)"):
        v_ab = equations.pair_velocity(pairs, v)
    Pi = None
    if settings.viscosity:
        with times.part("artificial viscosity"):
            approach = None if viscosity_gradient is None else equations.reconstructed_approach(
                pairs, v_ab, viscosity_gradient)
            Pi = equations.artificial_viscosity(pairs, v_ab, rho, c0, h, settings.alpha, settings.beta, switch, approach)
    artificial_stress_term = None
    if R is not None:
        with times.part("artificial stress"):
            artificial_stress_term = equations.artificial_stress_pair_term(
                pairs, R, settings.W_dx, settings.artificial_stress_exponent,
                only_where_tensile=settings.skip_inactive_physics)
    with times.part("momentum, Eq. (6)"):
        dvdt = equations.acceleration(pairs, m, rho, sigma, P, Pi, None, artificial_stress_term)
    with times.part("continuity, Eq. (3)"):
        drhodt = equations.density_rate(pairs, m, v_ab, P)
    if L is None:
        with times.part("velocity gradient"):
            L = equations.velocity_gradient(pairs, m, v_ab, rho)
    with times.part("energy ledger"):
        viscous_power, viscous_power_inside, viscous_power_between_bodies = 0.0, None, 0.0
        if Pi is not None:
            pair_power = equations.artificial_viscosity_pair_power(pairs, m, v_ab, Pi)
            viscous_power = equations.artificial_viscosity_power(pairs, m, v_ab, Pi, pair_power)
            viscous_power_inside, viscous_power_between_bodies = equations.viscous_power_where(pairs, pair_power)
        artificial_stress_power = 0.0
        if artificial_stress_term is not None:
            artificial_stress_power = equations.artificial_stress_power(pairs, m, v_ab, artificial_stress_term)
        contact_pairs = np.zeros((2, 0), dtype=int)
        if not pairs.same_body.all():
            touching = ~pairs.same_body & pairs.interacting
            contact_pairs = np.stack([pairs.i[touching], pairs.j[touching]])
    return PairSums(dvdt=dvdt, drhodt=drhodt, L=L, viscous_power=viscous_power,
                    artificial_stress_power=artificial_stress_power, contact_pairs=contact_pairs,
                    viscous_power_inside=viscous_power_inside,
                    viscous_power_between_bodies=viscous_power_between_bodies)


def evaluate_rates(particles, x, v, rho, S, settings, neighbours, times=NO_TIMING):
    """All rates at state (x, v, rho, S); S must already be plastically limited (Sec. 2.3).

    ``neighbours`` is a :class:`sphref.physics.neighbours.NeighbourList` for these particles; ``times`` a
    :class:`sphref.physics.timing.PartTimes` that collects the time of each part. The pair sums are taken
    block by block (:meth:`sphref.physics.neighbours.NeighbourList.blocks`) and added up. With a viscosity
    switch (``settings.viscosity_switch``) or the reconstructed viscosity, the velocity gradient they need
    before Pi_ab is summed in a first pass over the blocks, which are kept for the second; the
    reconstructed viscosity corrects it (Bonet & Lok 1999) for the updated-Lagrangian particles, while
    the pairs inside total-Lagrangian bodies keep the paper's Pi_ab.
    """
    p = particles
    if settings.reference is not None and neighbours.total_lagrangian is None:
        raise ValueError("the neighbour list keeps the pairs inside total-Lagrangian bodies, which would count "
                         "them twice: build it with NeighbourList.for_particles")
    with times.part("pressure and stress, Eqs. (5), (10)"):
        P = equations.pressure(rho, p.rho0, p.c0)  # Eq. (10)
        sigma = equations.stress_tensor(P, S)  # Eq. (5)
    R = None
    if settings.artificial_stress_epsilon is not None:
        with times.part("artificial stress"):
            R = artificial_stress(p, sigma, rho, settings)
    inside_kinematics = None
    if settings.reference is not None:
        with times.part("total-Lagrangian bodies"):
            inside_kinematics = total_lagrangian.Kinematics.of(settings.reference, x, v)
    blocks, block_L, switch, viscosity_gradient = neighbours.blocks(x), None, None, None
    if (settings.viscosity_switch is not None or settings.viscosity_reconstructed) and settings.viscosity:
        with times.part("neighbour search"):
            blocks = list(blocks)
        with times.part("velocity gradient"):
            block_L, L = [], np.zeros((p.n, 3, 3))
            G, M = np.zeros((p.n, p.dim, p.dim)), np.zeros((p.n, p.dim, p.dim))  # Bonet & Lok's sums, if needed
            for pairs in blocks:
                r = pairs.rows
                v_ab = equations.pair_velocity(pairs, v[r])
                block_L.append(equations.velocity_gradient(pairs, p.m[r], v_ab, rho[r]))
                L[r] += block_L[-1]
                if settings.viscosity_reconstructed:
                    G_of_block, M_of_block = equations.correction_sums(pairs, p.m[r], rho[r], v_ab)
                    G[r] += G_of_block
                    M[r] += M_of_block
            if settings.viscosity_reconstructed:
                L = equations.corrected_velocity_gradient(G, M, L)
            if inside_kinematics is not None:
                L = inside_kinematics.velocity_gradient_in(L, settings.reference.members)
        with times.part("artificial viscosity"):
            if settings.viscosity_reconstructed:
                viscosity_gradient = L
            else:
                switch = equations.VISCOSITY_SWITCHES[settings.viscosity_switch](L, p.c0, p.h)
    dvdt, drhodt, L = np.zeros((p.n, p.dim)), np.zeros(p.n), np.zeros((p.n, 3, 3))
    viscous_power = artificial_stress_power = viscous_power_between_bodies = 0.0
    viscous_power_inside = np.zeros(p.n) if settings.viscosity else None
    contact_pairs = []
    blocks = iter(blocks)
    for number in itertools.count():
        with times.part("neighbour search"):
            pairs = next(blocks, None)
        if pairs is None:
            break
        r = pairs.rows
        block = pair_sums(pairs, p.m[r], p.c0[r], p.h, v[r], rho[r], sigma[r], P[r], None if R is None else R[r],
                          settings, times, switch=None if switch is None else switch[r],
                          L=None if block_L is None else block_L[number],
                          viscosity_gradient=None if viscosity_gradient is None else viscosity_gradient[r])
        dvdt[r] += block.dvdt
        drhodt[r] += block.drhodt
        L[r] += block.L
        viscous_power += block.viscous_power
        if block.viscous_power_inside is not None:
            viscous_power_inside[r] += block.viscous_power_inside
            viscous_power_between_bodies += block.viscous_power_between_bodies
        artificial_stress_power += block.artificial_stress_power
        contact_pairs.append(global_index(r, block.contact_pairs))
    if settings.gravity is not None:
        dvdt += settings.gravity
    hourglass_power = 0.0
    if settings.reference is not None:  # inside total-Lagrangian bodies, from the reference configuration
        with times.part("total-Lagrangian bodies"):
            inside = total_lagrangian_rates(p, x, v, rho, sigma, settings, inside_kinematics, switch)
            dvdt += inside.dvdt
            L = inside_kinematics.velocity_gradient_in(L, settings.reference.members)
            drhodt += inside.drhodt
            viscous_power += inside.viscous_power
            if inside.viscous_power_inside is not None:
                viscous_power_inside += inside.viscous_power_inside
            hourglass_power = inside.hourglass_power
    dvdt[p.fixed] = 0.0  # Sec. 3: the wall's end rows keep zero velocity
    with times.part("stress rate, Eqs. (7)-(9)"):
        dSdt = equations.deviatoric_stress_rate(S, equations.strain_rate(L), equations.rotation_rate(L), p.G)
    return Rates(dvdt=dvdt, drhodt=drhodt, dSdt=dSdt, viscous_power=viscous_power,
                 artificial_stress_power=artificial_stress_power,
                 contact_pairs=np.concatenate(contact_pairs, axis=1) if contact_pairs else np.zeros((2, 0), dtype=int),
                 hourglass_power=hourglass_power, L=L, viscosity_switch=switch, viscosity_gradient=viscosity_gradient,
                 viscous_power_inside=viscous_power_inside, viscous_power_between_bodies=viscous_power_between_bodies)


@dataclass
class InsideRates:
    """What the reference pairs inside total-Lagrangian bodies contribute to a force evaluation."""

    dvdt: np.ndarray  # (N, d), zero outside the total-Lagrangian bodies
    L: np.ndarray  # (N, d, d) velocity gradient dF/dt F^-1 (identity-based, meaningful on members only)
    drhodt: np.ndarray  # (N,) -rho tr L on members, zero elsewhere
    viscous_power: float
    hourglass_power: float
    viscous_power_inside: np.ndarray | None = None  # (N,) each member's share of viscous_power


def total_lagrangian_rates(p, x, v, rho, sigma, settings, kinematics, switch=None):
    """The rates that pairs inside total-Lagrangian bodies contribute (:mod:`sphref.physics.total_lagrangian`):
    the first Piola-Kirchhoff stress per particle from ``kinematics`` (a
    :class:`sphref.physics.total_lagrangian.Kinematics` at x, v), then the pair forces block by block.
    ``switch`` is the viscosity limiter of every particle, or None for the paper's Pi_ab."""
    reference, F, L = settings.reference, kinematics.F, kinematics.L
    P = total_lagrangian.first_piola_kirchhoff(sigma, kinematics.F_inverse, kinematics.J)
    dvdt = np.zeros_like(v)
    viscous_power = hourglass_power = 0.0
    viscous_power_inside = np.zeros(p.n) if settings.viscosity else None
    for block in reference.blocks:
        r = block.rows
        pairs = block.current_pairs(x[r])
        v_ab = equations.pair_velocity(pairs, v[r])
        hourglass, hourglass_pair_force = total_lagrangian.hourglass_force(block, F[r], pairs)
        dvdt[r] += (total_lagrangian.stress_force(block, P[r]) + hourglass) / p.m[r, None]
        hourglass_power += float(np.sum(np.einsum("kp,kp->p", hourglass_pair_force, v_ab)))
        if settings.viscosity:
            m = p.m[r]
            Pi = equations.artificial_viscosity(pairs, v_ab, rho[r], p.c0[r], p.h, settings.alpha, settings.beta,
                                                None if switch is None else switch[r])
            viscous_term = Pi * pairs.gradW_ab
            dvdt[r] += pairs.sum_over_pairs(-m[pairs.j] * viscous_term, m[pairs.i] * viscous_term)
            pair_power = equations.artificial_viscosity_pair_power(pairs, m, v_ab, Pi)
            viscous_power += equations.artificial_viscosity_power(pairs, m, v_ab, Pi, pair_power)
            viscous_power_inside[r] += equations.viscous_power_where(pairs, pair_power)[0]
    drhodt = np.where(reference.members, -rho * np.einsum("nkk->n", L), 0.0)
    return InsideRates(dvdt=dvdt, L=L, drhodt=drhodt, viscous_power=viscous_power, hourglass_power=hourglass_power,
                       viscous_power_inside=viscous_power_inside)


def time_step(particles, rates, cfl):
    """Explicit time step: dt = C min(h / max_a(c_L,a + |v_a|), sqrt(h / max_a |dv_a/dt|)).

    The first bound is the acoustic (Courant) condition with the longitudinal wave speed
    c_L = sqrt((K + 4G/3)/rho_0), the fastest signal in an elastic solid (the paper's c_0 = sqrt(K/rho_0)
    underestimates it); the second is Monaghan's force condition. The paper states neither. With
    C = 1 this is what the answer key calls the stable time step (``dt_stable``), but it is not a
    proven stability limit: it leaves out the viscous term of Monaghan's Courant condition (Monaghan
    1992, Annu. Rev. Astron. Astrophys. 30, 543-574: the artificial viscosity raises the signal speed),
    and C = 0.6 is unstable for the total-Lagrangian wall two particles thick at 20 mm
    (verification/stability/REPORT.md; docs/modelling.md, decision 9).
    """
    p = particles
    speed = np.sqrt(np.einsum("nk,nk->n", p.v, p.v))
    dt_acoustic = p.h / np.max(p.c_L + speed)
    a_max = np.sqrt(np.max(np.einsum("nk,nk->n", rates.dvdt, rates.dvdt)))
    dt_force = np.sqrt(p.h / a_max) if a_max > 0 else np.inf
    return cfl * min(dt_acoustic, dt_force)


@dataclass
class StepRecord:
    """The works one step books in the energy ledger (plastic, viscous, artificial stress, hourglass)
    and the rates it started from."""

    dt: float
    plastic_dissipation: np.ndarray  # (N,) plastic work of each particle's committed return mapping:
    # trapezoidal in the flow stress, hardening's stored energy included, not only dissipation (decision 20)
    viscous_work: float  # energy removed by the artificial viscosity, trapezoidal in time
    artificial_stress_work: float  # work done by the artificial stress, trapezoidal in time
    rates: Rates  # rates at the start of the step
    hourglass_work: float = 0.0  # work done by the hourglass control, trapezoidal in time
    viscous_dissipation: np.ndarray | None = None  # (N,) viscous_work's share of each particle, from the pairs
    # inside its body (Rates.viscous_power_inside, trapezoidal in time); None when there is no viscosity
    viscous_work_between_bodies: float = 0.0  # viscous_work's share of the pairs between bodies

    @property
    def plastic_work(self):
        """Plastic work of this step's return mapping, all particles."""
        return float(self.plastic_dissipation.sum())


def returned_particles(particles, settings):
    """The particles whose stress is radially returned (Eqs. (12)-(16)): those that can yield, or all of
    them when ``settings.skip_inactive_physics`` is off (for the others sigma_y = inf and nothing changes)."""
    return np.flatnonzero(particles.plastic) if settings.skip_inactive_physics else np.arange(particles.n)


def improved_euler_step(particles, settings, cfl, neighbours, max_dt=np.inf, times=NO_TIMING, dt=None):
    """Advance ``particles`` in place by one Improved Euler (Heun) step, Sec. 2.3.

    1. rates k0 at the current state;
    2. dt from :func:`time_step`, or the fixed ``dt`` if one is given (``simulation.fixed_dt``,
       ``sphref step``), at most ``max_dt``;
    3. predictor: y* = y + dt k0; S* is returned to the yield surface provisionally;
    4. rates k1 at the predicted state;
    5. corrector: y_{n+1} = y + dt (k0 + k1) / 2;
    6. radial return of the corrected S, committing eps_p and sigma_y (Eqs. 12-16).

    ``times`` (a :class:`sphref.physics.timing.PartTimes`) collects the time of each part.
    """
    p = particles
    k0 = evaluate_rates(p, p.x, p.v, p.rho, p.S, settings, neighbours, times)
    with times.part("time step and update"):
        dt = min(time_step(p, k0, cfl) if dt is None else dt, max_dt)
        x_pred = p.x + dt * p.v
        v_pred = p.v + dt * k0.dvdt
        rho_pred = p.rho + dt * k0.drhodt
        S_pred = p.S + dt * k0.dSdt
    plastic = returned_particles(p, settings)
    with times.part("plasticity, Eqs. (12)-(16)"):
        if plastic.size:
            S_pred[plastic] = radial_return(S_pred[plastic], p.sigma_y[plastic], p.G[plastic], p.H[plastic]).S

    k1 = evaluate_rates(p, x_pred, v_pred, rho_pred, S_pred, settings, neighbours, times)

    with times.part("time step and update"):
        p.x = p.x + 0.5 * dt * (p.v + v_pred)
        p.v = p.v + 0.5 * dt * (k0.dvdt + k1.dvdt)
        p.rho = p.rho + 0.5 * dt * (k0.drhodt + k1.drhodt)
        S_trial = p.S + 0.5 * dt * (k0.dSdt + k1.dSdt)
    plastic_dissipation = np.zeros(p.n)
    with times.part("plasticity, Eqs. (12)-(16)"):
        if plastic.size:
            returned = radial_return(S_trial[plastic], p.sigma_y[plastic], p.G[plastic], p.H[plastic])
            plastic_dissipation[plastic] = plastic_work(returned.delta_eps_p, p.sigma_y[plastic], returned.sigma_y,
                                                        p.m[plastic] / p.rho[plastic])
            S_trial[plastic] = returned.S
            p.eps_p[plastic] += returned.delta_eps_p  # Eq. (13)
            p.sigma_y[plastic] = returned.sigma_y  # Eq. (14)
    p.S = S_trial
    viscous_work = 0.5 * dt * (k0.viscous_power + k1.viscous_power)
    artificial_stress_work = 0.5 * dt * (k0.artificial_stress_power + k1.artificial_stress_power)
    hourglass_work = 0.5 * dt * (k0.hourglass_power + k1.hourglass_power)
    viscous_dissipation = None
    if k0.viscous_power_inside is not None:
        viscous_dissipation = 0.5 * dt * (k0.viscous_power_inside + k1.viscous_power_inside)
    return StepRecord(dt=dt, plastic_dissipation=plastic_dissipation, viscous_work=viscous_work,
                      artificial_stress_work=artificial_stress_work, rates=k0, hourglass_work=hourglass_work,
                      viscous_dissipation=viscous_dissipation,
                      viscous_work_between_bodies=0.5 * dt * (k0.viscous_power_between_bodies
                                                              + k1.viscous_power_between_bodies))
