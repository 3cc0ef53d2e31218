"""The SPH equations of an elastic solid, Cleary (2009) Eqs. (3)-(10), plus Gray et al. (2001)'s artificial stress.

Each function is one equation, in the paper's order and symbols. Arrays: positions and velocities are
(N, d); stresses are always (N, 3, 3) so that plane strain (d = 2) keeps S_zz. Pair quantities put the
pair index last, (d, P) or (d, d, P), as :class:`sphref.physics.neighbours.Pairs` explains.

Contact between bodies (a modelling decision the paper leaves open: docs/modelling.md, decision 4): a pair of
particles from different bodies interacts only by pressure and artificial viscosity, and only in
compression, so that bodies can push on each other and part again; the velocity gradient of
Eqs. (8)-(9) uses same-body neighbours only. The continuity equation (3) uses the other body's
neighbours too, which is what lets an approaching body raise the pressure at the contact face, but
only for a particle in compression (see :func:`density_rate`).
"""

from dataclasses import dataclass

import numpy as np


def per_pair(values, index):
    """Gather per-particle values (N, ...) for the pairs' members ``index`` as (..., P)."""
    components = values.shape[1:]
    by_component = np.ascontiguousarray(values.reshape(len(values), -1).T)
    return np.take(by_component, index, axis=1).reshape(components + (len(index),))


def pair_velocity(pairs, v):
    """v_ab = v_a - v_b for every pair, (d, P)."""
    return per_pair(v, pairs.i) - per_pair(v, pairs.j)


def density_rate(pairs, m, v_ab, P=None):
    """Continuity equation, Cleary (2009) Eq. (3).

    .. math:: \\frac{d\\rho_a}{dt} = \\sum_b m_b (\\mathbf{v}_a - \\mathbf{v}_b) \\cdot \\nabla_a W_{ab}

    Both members of a pair get the same v_ab . grad_a W_ab, since swapping a and b flips both factors.

    A neighbour b from another body counts for particle a only while a is in compression, P_a >= 0
    (docs/modelling.md, decision 4). The momentum equation passes no tension between bodies, so with this rule each
    cross-body term changes a's internal energy by exactly the work its contact force does. Without it,
    bodies that part leave their contact faces in spurious tension (hundreds of MPa in the bar-on-bar
    check of verification/), and energy appears from nowhere.

    Parameters
    ----------
    pairs : Pairs; m : (N,) masses; v_ab : (d, P) from :func:`pair_velocity`;
    P : (N,) pressure, needed only when some pairs join different bodies.

    Returns
    -------
    (N,) array, kg m^-3 s^-1.
    """
    divergence_term = np.einsum("kp,kp->p", v_ab, pairs.gradW_ab)
    term_a, term_b = m[pairs.j] * divergence_term, m[pairs.i] * divergence_term
    if not pairs.same_body.all():
        compressed = P >= 0.0
        term_a = np.where(pairs.same_body | compressed[pairs.i], term_a, 0.0)
        term_b = np.where(pairs.same_body | compressed[pairs.j], term_b, 0.0)
    return pairs.sum_over_pairs(term_a, term_b)


def pressure(rho, rho0, c0):
    """Linear equation of state, Cleary (2009) Eq. (10): P = c_0^2 (rho - rho_0)."""
    return c0**2 * (rho - rho0)


def stress_tensor(P, S):
    """Total stress, Cleary (2009) Eq. (5): sigma = -P I + S. Returns (N, 3, 3)."""
    return S - P[:, None, None] * np.eye(3)


def velocity_gradient(pairs, m, v_ab, rho):
    """SPH velocity gradient L^{ij} = dv^i/dx^j from same-body neighbours, the input of Eqs. (8)-(9).

    .. math:: \\frac{\\partial v^i}{\\partial x^j}\\Big|_a
              = -\\frac{1}{\\rho_a} \\sum_b m_b (v_a^i - v_b^i) \\frac{\\partial W_{ab}}{\\partial x_a^j}

    The paper leaves the SPH form to the reader ("straight forward to derive"). What this form gives
    (docs/modelling.md, decision 8, with the measurements):

    - its trace is -(1/rho) d rho/dt of the continuity equation (3), but only for a particle with no
      neighbour in another body: Eq. (3) counts a compressed particle's cross-body neighbours
      (:func:`density_rate`), this sum does not, so at a contact face tr L != -rho_dot / rho;
    - with Eq. (6), the power of the stress forces is exactly minus the discrete stress power,
      sum_a m_a v_a . dv_a/dt = -sum_a (m_a / rho_a) sigma_a : L_a (an identity of the pair sums, to
      round-off);
    - it does not make the semi-discrete equations conserve energy: Eq. (7) is hypoelastic and has
      no stored energy, and the deviatoric energy the ledger books, (m / rho) S:S / (4G), also changes
      by -sum m S:S rho_dot / (4 G rho^2), which the stress power lacks (+555 W/m on the conformance
      case perturbed-lattice-2d with viscosity and artificial stress off).

    Only same-body pairs enter: a body does not shear or rotate with the neighbouring body it touches.
    In plane strain the z-row and z-column are zero.

    Returns
    -------
    (N, 3, 3) array, s^-1.
    """
    d = v_ab.shape[0]
    v_ab_same_body = v_ab if pairs.same_body.all() else v_ab * pairs.same_body
    gradW = pairs.gradW_ab[None, :, :]
    summed = pairs.sum_over_pairs(
        (m[pairs.j] * v_ab_same_body)[:, None, :] * gradW, (m[pairs.i] * v_ab_same_body)[:, None, :] * gradW
    )
    L = np.zeros((pairs.n_particles, 3, 3))
    L[:, :d, :d] = -summed / rho[:, None, None]
    return L


def strain_rate(L):
    """Strain-rate tensor, Cleary (2009) Eq. (8): eps_dot^{ij} = (dv^i/dx^j + dv^j/dx^i) / 2.

    The paper prints Eq. (8) as (dv^i/dx^i + dv^j/dx^i) / 2: its first term repeats the index i, a
    misprint (as printed the tensor would not be symmetric, and its first term would not depend on j).
    This is the symmetric part of L, the counterpart of Eq. (9)'s antisymmetric part
    (docs/modelling.md, decision 3, beside the sign of Pi_ab).
    """
    return 0.5 * (L + np.swapaxes(L, 1, 2))


def rotation_rate(L):
    """Jaumann rotation tensor, Cleary (2009) Eq. (9): Omega^{ij} = (dv^i/dx^j - dv^j/dx^i) / 2."""
    return 0.5 * (L - np.swapaxes(L, 1, 2))


def deviatoric_stress_rate(S, eps_dot, Omega, G):
    """Material rate dS/dt of the deviatoric stress, Cleary (2009) Eq. (7), after Gray et al. (2001).

    .. math:: \\frac{dS^{ij}}{dt} = 2G\\left(\\dot\\varepsilon^{ij} - \\tfrac{1}{3}\\delta^{ij}\\dot\\varepsilon^{kk}\\right)
              + S^{ik}\\Omega^{jk} + \\Omega^{ik}S^{kj}

    i.e. 2G dev(eps_dot) + S Omega^T + Omega S. This is the rate the integrator adds to S, not the
    Jaumann rate: the Jaumann (objective) rate of S is dS/dt - Omega S - S Omega^T, which Eq. (7) sets
    to 2G dev(eps_dot); the other two terms rotate S with the material (Omega, Eq. (9), is the
    Jaumann rotation tensor). In plane strain eps_dot^{zz} = 0 but dS^{zz}/dt is not.

    Parameters
    ----------
    S, eps_dot, Omega : (N, 3, 3); G : (N,) shear modulus.
    """
    trace = np.einsum("nkk->n", eps_dot)
    deviatoric_rate = eps_dot - (trace / 3.0)[:, None, None] * np.eye(3)
    return 2.0 * G[:, None, None] * deviatoric_rate + S @ Omega.transpose(0, 2, 1) + Omega @ S


def artificial_viscosity(pairs, v_ab, rho, c0, h, alpha, beta, switch=None, approach=None):
    """Monaghan's artificial viscous stress Pi_ab, Cleary (2009) text after Eq. (6).

    .. math::

        \\Pi_{ab} = \\frac{-\\alpha \\bar c_{ab} \\eta_{ab} + \\beta \\eta_{ab}^2}{\\bar\\rho_{ab}}
        \\quad \\text{if } \\mathbf{v}_{ab}\\cdot\\mathbf{r}_{ab} < 0, \\qquad 0 \\text{ otherwise},
        \\qquad \\eta_{ab} = \\frac{h\\, \\mathbf{v}_{ab}\\cdot\\mathbf{r}_{ab}}{r_{ab}^2 + 0.01 h^2}

    The 0.01 h^2 keeps eta finite for close pairs (Monaghan 1992; the paper's printed formula omits it).
    Pi_ab >= 0 for approaching pairs. c_0 of a pair is the mean of the two particles' values.

    ``switch`` (N,), if given, is a limiter f in [0, 1] per particle (:data:`VISCOSITY_SWITCHES`), and
    Pi_ab is multiplied by (f_a + f_b) / 2, as Balsara (1995) does. ``approach`` (P,), if given, replaces
    v_ab . r_ab in eta_ab: the reconstructed viscosity's :func:`reconstructed_approach`.

    Returns
    -------
    (P,) array, in the units of P / rho^2.
    """
    if approach is None:
        approach = np.einsum("kp,kp->p", v_ab, pairs.x_ab)
    eta = h * np.minimum(approach, 0.0) / (pairs.r_ab**2 + 0.01 * h**2)
    c_mean = 0.5 * (c0[pairs.i] + c0[pairs.j])
    rho_mean = 0.5 * (rho[pairs.i] + rho[pairs.j])
    Pi = (-alpha * c_mean * eta + beta * eta**2) / rho_mean
    return Pi if switch is None else 0.5 * (switch[pairs.i] + switch[pairs.j]) * Pi


def artificial_stress(sigma, rho, epsilon, d):
    """Gray, Monaghan & Swift (2001) artificial stress R_a against the tensile instability.

    In the principal frame of the in-plane stress, each tensile principal stress gets a repulsive
    correction, R'^{ii} = -epsilon sigma'^{ii} / rho^2 if sigma'^{ii} > 0, else 0; R is that
    diagonal tensor rotated back. It enters Eq. (6) as f_ab^n (R_a + R_b), see :func:`acceleration`.
    In 2-D the principal stresses are sigma_mean +- radius of Mohr's circle, and R is built from the
    two projectors onto the principal directions, which is several times faster than ``eigh``.

    Returns
    -------
    (N, d, d) array, same units as sigma / rho^2.
    """
    scale = -epsilon / rho**2
    if d == 3:
        principal, axes = np.linalg.eigh(sigma)
        return np.einsum("nik,nk,njk->nij", axes, scale[:, None] * np.maximum(principal, 0.0), axes)
    sxx, syy, sxy = sigma[:, 0, 0], sigma[:, 1, 1], sigma[:, 0, 1]
    mean, half_difference = 0.5 * (sxx + syy), 0.5 * (sxx - syy)
    radius = np.hypot(half_difference, sxy)
    safe_radius = np.where(radius > 0.0, radius, 1.0)
    # projector onto the major principal direction: (I + (sigma - mean I) / radius) / 2
    cos2, sin2 = np.where(radius > 0.0, half_difference / safe_radius, 1.0), np.where(radius > 0.0, sxy / safe_radius, 0.0)
    major = scale * np.maximum(mean + radius, 0.0)
    minor = scale * np.maximum(mean - radius, 0.0)
    R = np.empty((len(rho), 2, 2))
    R[:, 0, 0] = 0.5 * (major + minor) + 0.5 * (major - minor) * cos2
    R[:, 1, 1] = 0.5 * (major + minor) - 0.5 * (major - minor) * cos2
    R[:, 0, 1] = R[:, 1, 0] = 0.5 * (major - minor) * sin2
    return R


SWITCH_FLOOR = 1e-4
"""The floor of the viscosity switches, in units of c_0 / h: Balsara (1995)'s 0.0001 c / h, which keeps
the ratio defined where the flow is at rest."""


def balsara_switch(L, c0, h):
    """Balsara (1995)'s limiter of the artificial viscosity, per particle, between 0 and 1.

    .. math:: f_a = \\frac{|\\nabla\\cdot\\mathbf v|_a}{|\\nabla\\cdot\\mathbf v|_a + |\\nabla\\times\\mathbf v|_a
              + 10^{-4} c_a / h}

    D. S. Balsara (1995), J. Comput. Phys. 121, 357-372, Eq. (4.1). Pi_ab is multiplied by
    (f_a + f_b) / 2 (:func:`artificial_viscosity`): near 1 in compression, near 0 in shear flow and
    rigid rotation, where the curl dominates. It does not see an irrotational isochoric flow (a body
    squashed flat: div v = curl v = 0 but the strain rate is not zero), where f is near 1 as soon as
    |div v| exceeds the floor.

    Parameters
    ----------
    L : (N, 3, 3) velocity gradient (:func:`velocity_gradient`); c0 : (N,) sound speed; h : smoothing length.
    """
    divergence = np.einsum("nkk->n", L)
    antisymmetric = L - np.swapaxes(L, 1, 2)
    curl = np.sqrt(0.5 * np.einsum("nij,nij->n", antisymmetric, antisymmetric))  # |curl v|
    return np.abs(divergence) / (np.abs(divergence) + curl + SWITCH_FLOOR * c0 / h)


VISCOSITY_SWITCHES = {"balsara": balsara_switch}

CORRECTION_DETERMINANT_FLOOR = 1e-2
"""|det M_a| below which :func:`corrected_velocity_gradient` keeps the uncorrected gradient. M_a is
dimensionless: the identity inside a body, about half of it across a flat free surface."""


def correction_sums(pairs, m, rho, v_ab):
    """The two same-body sums of Bonet & Lok (1999)'s kernel-gradient correction, (N, d, d) each:

    .. math:: G_a = \\sum_b V_b (\\mathbf v_b - \\mathbf v_a) \\otimes \\nabla_a W_{ab}, \\qquad
              M_a = \\sum_b V_b (\\mathbf x_b - \\mathbf x_a) \\otimes \\nabla_a W_{ab},
              \\qquad V_b = m_b / \\rho_b

    J. Bonet & T.-S. L. Lok (1999), Comput. Methods Appl. Mech. Engrg. 180, 97-115. For a linear field
    v = A x, G_a = A M_a at every particle, so G_a M_a^{-1} = A exactly, at a free surface too. Both
    members of a pair get the same outer product (both factors change sign), times the other's volume.
    """
    V = m / rho
    same = pairs.same_body
    gradW = pairs.gradW_ab[None, :, :]
    v_same, x_same = (v_ab, pairs.x_ab) if same.all() else (v_ab * same, pairs.x_ab * same)
    G = -pairs.sum_over_pairs((V[pairs.j] * v_same)[:, None, :] * gradW, (V[pairs.i] * v_same)[:, None, :] * gradW)
    M = -pairs.sum_over_pairs((V[pairs.j] * x_same)[:, None, :] * gradW, (V[pairs.i] * x_same)[:, None, :] * gradW)
    return G, M


def corrected_velocity_gradient(G, M, L):
    """L_a = G_a M_a^{-1} (:func:`correction_sums`), the velocity gradient that is exact for a linear field,
    as (N, 3, 3); where |det M_a| < :data:`CORRECTION_DETERMINANT_FLOOR` (too few neighbours, or all on one
    line) the given ``L`` is kept. The reconstructed viscosity's input only: Eqs. (8)-(9) keep theirs."""
    d = G.shape[1]
    invertible = np.abs(np.linalg.det(M)) >= CORRECTION_DETERMINANT_FLOOR
    M_safe = np.where(invertible[:, None, None], M, np.eye(d))
    corrected = L.copy()
    corrected[:, :d, :d] = np.where(invertible[:, None, None], G @ np.linalg.inv(M_safe), L[:, :d, :d])
    return corrected


def reconstructed_approach(pairs, v_ab, L):
    """The approach rate of a pair, v_ab . r_ab, less the part its members' velocity gradients explain:
    the input of Pi_ab under ``simulation.viscosity = "reconstructed"`` (:func:`artificial_viscosity`).

    Each member's velocity is extrapolated linearly to the pair's midpoint, v_a - L_a r_ab / 2 and
    v_b + L_b r_ab / 2 (Frontiere, Raskin & Owen 2017, J. Comput. Phys. 332, 160-209, the viscosity of
    CRKSPH), with their limiter phi = max(0, min(1, 4 q / (1 + q)^2)), q = (r_ab . L_a r_ab) /
    (r_ab . L_b r_ab): phi = 1 where the two gradients agree (a resolved, locally linear flow, whose
    jump across the pair is removed), falling to 0 where they differ (a discontinuity). So

    .. math:: \\hat a_{ab} = \\mathbf v_{ab}\\cdot\\mathbf r_{ab}
              - \\tfrac{\\phi_{ab}}{2}\\, \\mathbf r_{ab}\\cdot(L_a + L_b)\\,\\mathbf r_{ab}

    bounded, unlike CRKSPH's, to lie between the pair's own approach rate and zero, and zero for a
    pair that is not approaching: then 0 <= Pi_ab <= the paper's Pi_ab on every pair, and the viscosity
    never does positive work (docs/modelling.md, decision 23). For v = A x with the corrected gradient
    (:func:`corrected_velocity_gradient`) it is zero on every pair.
    """
    d = v_ab.shape[0]
    La_r = np.einsum("klp,lp->kp", per_pair(L[:, :d, :d], pairs.i), pairs.x_ab)
    Lb_r = np.einsum("klp,lp->kp", per_pair(L[:, :d, :d], pairs.j), pairs.x_ab)
    slope_a, slope_b = np.einsum("kp,kp->p", pairs.x_ab, La_r), np.einsum("kp,kp->p", pairs.x_ab, Lb_r)
    q = np.divide(slope_a, slope_b, out=np.zeros_like(slope_a), where=slope_b != 0.0)
    phi = np.where(q > 0.0, 4.0 * q / (1.0 + np.abs(q)) ** 2, 0.0)
    own = np.einsum("kp,kp->p", v_ab, pairs.x_ab)  # the pair's own approach rate, v_ab . r_ab
    reconstructed = own - 0.5 * phi * (slope_a + slope_b)
    return np.where(own < 0.0, np.clip(reconstructed, own, 0.0), 0.0)


TENSILE_SUBSET_LIMIT = 0.5  # beyond this fraction of the pairs, computing all of them is faster


@dataclass
class ArtificialStressTerm:
    """f_ab^n (R_a + R_b) on the pairs ``where`` (an index array, or ``slice(None)`` for every pair).

    On every other pair the term is zero: R vanishes for a particle with no tensile principal stress,
    so only pairs with a member in tension need it (:func:`artificial_stress_pair_term`).
    """

    where: np.ndarray | slice
    value: np.ndarray  # (d, d, pairs in ``where``)


def artificial_stress_pair_term(pairs, R, W_dx, n, only_where_tensile=True):
    """The pair factor f_ab^n (R_a + R_b) of Gray et al. (2001), with f_ab = W(r_ab) / W(dx).

    ``only_where_tensile`` computes it only for pairs with a member whose R is not zero, which gives
    the same accelerations (the others add exact zeros) and saves the work where little is in tension:
    a body in flight, or before an impact has spread. Where most pairs have a member in tension (in
    contact, 70-90 % of them), gathering the subset costs more than it saves (benchmarks/README.md),
    so beyond ``TENSILE_SUBSET_LIMIT`` of the pairs every pair is computed.
    Computed for same-body and cross-body pairs alike; :func:`acceleration` drops the latter.
    """
    where = slice(None)
    if only_where_tensile:
        tensile = np.any(R != 0.0, axis=(1, 2))
        subset = np.flatnonzero(tensile[pairs.i] | tensile[pairs.j])
        if len(subset) <= TENSILE_SUBSET_LIMIT * len(pairs.i):
            where = subset
    i, j = pairs.i[where], pairs.j[where]
    f_n = (pairs.W_ab[where] / W_dx) ** n
    return ArtificialStressTerm(where=where, value=f_n * (per_pair(R, i) + per_pair(R, j)))


def acceleration(pairs, m, rho, sigma, P, Pi, g, artificial_stress_term=None):
    """Momentum equation, Cleary (2009) Eq. (6), with the viscosity's sign as an extra pressure.

    Same-body pairs:

    .. math:: \\frac{d\\mathbf{v}_a}{dt} = \\sum_b m_b \\left(\\frac{\\sigma_a}{\\rho_a^2} + \\frac{\\sigma_b}{\\rho_b^2}
              - \\Pi_{ab}\\mathbf{I} + f_{ab}^n (R_a + R_b)\\right)\\cdot\\nabla_a W_{ab} + \\mathbf{g}_a

    The paper prints "+ Pi_ab I". With sigma = -P I + S and Pi_ab >= 0 for approaching pairs that sign
    would make the viscosity pull approaching particles together; Monaghan (1992) adds Pi_ab to
    P_a/rho_a^2 + P_b/rho_b^2, which in terms of sigma is "- Pi_ab I" (docs/modelling.md, decision 3).

    Pairs from different bodies carry compression only (docs/modelling.md, decision 4):
    (-(max(P_a, 0)/rho_a^2 + max(P_b, 0)/rho_b^2) - Pi_ab) I . grad_a W_ab.

    Parameters
    ----------
    sigma : (N, 3, 3) total stress; P : (N,) pressure; Pi : (P,) from :func:`artificial_viscosity`, or
    None when there is no viscosity; g : (d,) body force, or None for none;
    artificial_stress_term : :class:`ArtificialStressTerm`, or None when off.

    Returns
    -------
    (N, d) array, m s^-2.
    """
    d = pairs.gradW_ab.shape[0]
    i, j, same = pairs.i, pairs.j, pairs.same_body
    sigma_over_rho2 = sigma[:, :d, :d] / rho[:, None, None] ** 2
    bracket = per_pair(sigma_over_rho2, i) + per_pair(sigma_over_rho2, j)
    if artificial_stress_term is not None:
        bracket[:, :, artificial_stress_term.where] += artificial_stress_term.value
    extra_pressure = Pi
    if not same.all():
        bracket *= same
        compression = np.maximum(P, 0.0) / rho**2
        contact_pressure = np.where(same, 0.0, compression[i] + compression[j])
        extra_pressure = contact_pressure if Pi is None else Pi + contact_pressure
    if extra_pressure is not None:
        for k in range(d):
            bracket[k, k] -= extra_pressure
    force_term = np.einsum("klp,lp->kp", bracket, pairs.gradW_ab)
    dvdt = pairs.sum_over_pairs(m[j] * force_term, -m[i] * force_term)
    return dvdt if g is None else dvdt + g


def artificial_viscosity_pair_power(pairs, m, v_ab, Pi):
    """The rate at which Pi_ab removes kinetic energy on each pair, (P,), >= 0:
    m_a m_b Pi_ab v_ab . grad_a W_ab (:func:`artificial_viscosity_power` is their sum)."""
    return m[pairs.i] * m[pairs.j] * Pi * np.einsum("kp,kp->p", v_ab, pairs.gradW_ab)


def artificial_viscosity_power(pairs, m, v_ab, Pi, pair_power=None):
    """Rate at which the artificial viscosity removes kinetic energy (W per unit depth in 2-D), >= 0.

    .. math:: \\dot W_{visc} = \\sum_{pairs} m_a m_b \\Pi_{ab}\\, \\mathbf{v}_{ab}\\cdot\\nabla_a W_{ab}

    This is minus the viscous part of d(kinetic energy)/dt implied by Eq. (6). ``pair_power``, if given,
    is :func:`artificial_viscosity_pair_power` of the same arguments, already computed.
    """
    if pair_power is None:
        pair_power = artificial_viscosity_pair_power(pairs, m, v_ab, Pi)
    return float(np.sum(pair_power))


def viscous_power_where(pairs, pair_power):
    """Where Pi_ab's power is taken: per particle, half of each same-body pair's power to each member,
    (n,) over the pairs' rows; and the power of the pairs between bodies, which belongs to neither body.
    Summed over the particles and added to the second, it is :func:`artificial_viscosity_power`
    to round-off."""
    if pairs.same_body.all():
        half, between = 0.5 * pair_power, 0.0
    else:
        half, between = np.where(pairs.same_body, 0.5 * pair_power, 0.0), float(np.sum(pair_power[~pairs.same_body]))
    return pairs.sum_over_pairs(half, half), between


def artificial_stress_power(pairs, m, v_ab, artificial_stress_term):
    """Rate at which the artificial stress does work on the particles (W per unit depth in 2-D).

    .. math:: \\dot W_{AS} = \\sum_{pairs} m_a m_b\\, \\mathbf{v}_{ab}\\cdot f_{ab}^n (R_a + R_b)\\cdot\\nabla_a W_{ab}

    over same-body pairs: the artificial-stress part of d(kinetic energy)/dt implied by Eq. (6). The
    artificial stress is not derived from a stored energy, so the ledger books this work separately.
    """
    where = artificial_stress_term.where
    i, j = pairs.i[where], pairs.j[where]
    force_term = np.einsum("klp,lp->kp", artificial_stress_term.value, pairs.gradW_ab[:, where])
    power = m[i] * m[j] * pairs.same_body[where] * np.einsum("kp,kp->p", v_ab[:, where], force_term)
    return float(np.sum(power))
