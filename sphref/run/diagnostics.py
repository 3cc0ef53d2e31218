"""Diagnostics of a run: centre-of-mass velocity, coefficient of restitution, plastic strain, energy.

The coefficient of restitution is the paper's (Sec. 4.1): "the ratio of the post-collisional speed to
the pre-collision speed of the projectile", with speeds of the projectile's centre of mass. The energy
ledger (per unit depth in plane strain) splits the initial energy into kinetic energy, stored elastic
energy, the work of the return mapping, of the artificial viscosity and of the artificial stress; what
is left is the residual: time-integration error (it shrinks with the time step where plasticity is
active) and one imbalance of the semi-discrete equations, which no time step removes: the stored
deviatoric energy (m/rho) S:S/(4G) changes with rho while the stress power has no such term. Eq. (7) is
hypoelastic and has no stored energy, so dE/dt = -sum m S:S rho_dot / (4 G rho^2) even when the stress
work balances exactly (+555 W/m on the conformance case perturbed-lattice-2d with viscosity and
artificial stress off; docs/modelling.md, decision 8).
"""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def centre_of_mass_velocity(particles, mask):
    """Mass-weighted mean velocity of the particles in ``mask``, (d,)."""
    m = particles.m[mask]
    return m @ particles.v[mask] / m.sum()


def coefficient_of_restitution(velocity_before, velocity_after):
    """|v_after| / |v_before| of the projectile's centre of mass (Cleary 2009, Sec. 4.1)."""
    return float(np.linalg.norm(velocity_after) / np.linalg.norm(velocity_before))


def max_plastic_strain(particles, mask):
    """Largest cumulative equivalent plastic strain eps_p among ``mask`` (0 for an empty mask)."""
    return float(particles.eps_p[mask].max(initial=0.0))


def kinetic_energy(particles, mask=None):
    """sum_a m_a |v_a|^2 / 2, over the particles in ``mask`` if one is given, else over all."""
    m, v = (particles.m, particles.v) if mask is None else (particles.m[mask], particles.v[mask])
    return float(0.5 * np.sum(m * np.einsum("nk,nk->n", v, v)))


def elastic_energy(particles, mask=None):
    """Stored elastic energy of the linear equation of state (10) plus the deviatoric part.

    .. math:: E_{el} = \\sum_a m_a \\left[c_0^2 \\left(\\ln\\frac{\\rho_a}{\\rho_0} + \\frac{\\rho_0}{\\rho_a} - 1\\right)
              + \\frac{S_a : S_a}{4 G \\rho_a}\\right]

    The first term is int P / rho^2 d rho with P = c_0^2 (rho - rho_0); the second is the shear
    strain energy S:S / (4G) per unit volume, times the particle volume m / rho. Over the particles
    in ``mask`` if one is given, else over all.
    """
    p = particles
    volumetric = p.c0**2 * (np.log(p.rho / p.rho0) + p.rho0 / p.rho - 1.0)
    deviatoric = np.einsum("nij,nij->n", p.S, p.S) / (4.0 * p.G * p.rho)
    per_particle = p.m * (volumetric + deviatoric)
    return float(np.sum(per_particle if mask is None else per_particle[mask]))


def vibration_energy(particles, mask):
    """The energy the particles in ``mask`` hold beyond their rigid motion: their kinetic energy less
    that of the rigid motion (translation with the centre of mass and rotation with the angular
    velocity omega = I^-1 L about it), plus their elastic energy (:func:`elastic_energy`). A body held
    by fixed particles has no rigid motion: all its kinetic energy counts.

    After two elastic bodies have touched and parted, this is the energy left ringing in each; an
    exact solution keeps it, and the artificial viscosity turns part of it into heat.
    """
    p = particles
    m, x, v = p.m[mask], p.x[mask], p.v[mask]
    if m.size == 0:
        return 0.0
    if p.fixed[mask].any():
        return kinetic_energy(p, mask) + elastic_energy(p, mask)
    with np.errstate(over="ignore", invalid="ignore"):  # numpy scalars: an overflow gives inf, not an exception
        r = x - m @ x / m.sum()
        u = v - m @ v / m.sum()  # velocity relative to the centre of mass
        relative_kinetic = 0.5 * np.sum(m * np.einsum("nk,nk->n", u, u))
        if p.dim == 2:
            angular_momentum = np.sum(m * (r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]))
            inertia = np.sum(m * np.einsum("nk,nk->n", r, r))
            rotational = 0.5 * angular_momentum**2 / inertia if inertia > 0 else 0.0
        else:
            angular_momentum = np.sum(m[:, None] * np.cross(r, u), axis=0)
            inertia = np.einsum("n,nk,nk->", m, r, r) * np.eye(3) - np.einsum("n,ni,nj->ij", m, r, r)
            omega = (np.linalg.lstsq(inertia, angular_momentum, rcond=None)[0] if np.all(np.isfinite(inertia))
                     else np.full(3, np.nan))  # a run that blew up: summary.json shows null
            rotational = 0.5 * angular_momentum @ omega
        return float(relative_kinetic - rotational) + elastic_energy(p, mask)


def in_contact(contact_pairs, body_id, body):
    """True if any of the ``contact_pairs`` (2, C) of particles of different bodies closer than 2h
    (:attr:`sphref.physics.integrator.Rates.contact_pairs`) has a particle of body ``body_id``."""
    return bool(np.any(body[contact_pairs] == body_id))


def count_pieces(x, support_radius):
    """Number of connected pieces of a body: components of the graph joining particles closer than 2h.

    Two particles farther apart than the kernel support never interact again in an updated-Lagrangian
    SPH body, so a body whose graph falls into several components has come apart. sphref has no
    fracture model, so for any of its bodies that is numerical fracture.
    """
    if len(x) < 2:
        return len(x)
    pairs = cKDTree(x).query_pairs(support_radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(x), len(x)))
    return int(connected_components(graph, directed=False)[0])


def exceeded_by_mass_fraction(values, m, fraction):
    """The value of a per-particle field (e.g. the plastic strain) that ``fraction`` of a body's mass
    (its undeformed area) reaches or exceeds.

    A quantile of the field's distribution: unlike the maximum, a one-particle extreme, it is an
    integral over a fixed share of the body and so has a limit as the particles are refined.
    """
    order = np.argsort(values)[::-1]
    share = np.cumsum(m[order]) / m.sum()
    return float(values[order][np.searchsorted(share, fraction * (1 - 1e-12))])


def mean_plastic_strain(eps_p, m):
    """Mass-weighted (undeformed-area-weighted) mean cumulative plastic strain of a body."""
    return float(m @ eps_p / m.sum())


def length_and_radius(x, centre, direction, dx):
    """The length of a body along ``direction`` (a unit vector) and its largest radius about the line
    along ``direction`` through ``centre``: the final length and mushroom radius of a Taylor test (m).

    Each particle stands for a cell of edge dx around it, so the body's material reaches dx/2 beyond
    its outermost particles: the length is the extent of the particles along the direction plus dx,
    and the radius the largest distance of a particle from the line plus dx/2. For an undeformed
    cylinder of whole rows that is its length, and its radius to within the lattice's staircase.
    """
    along = (x - centre) @ direction
    across = (x - centre) - along[:, None] * direction
    radius = np.sqrt(np.einsum("nk,nk->n", across, across))
    return float(along.max() - along.min() + dx), float(radius.max() + 0.5 * dx)
