"""Von Mises plasticity with linear isotropic hardening by radial return, Cleary (2009) Eqs. (12)-(16).

The return mapping of Wilkins (1964), ref. [12] of the paper: an elastic trial deviatoric stress
S_Tr that lies outside the yield surface is scaled back onto it along the radius of the deviatoric
plane, and the cumulative equivalent plastic strain eps_p and the yield stress sigma_y grow.
"""

from typing import NamedTuple

import numpy as np


def von_mises_stress(S):
    """Von Mises equivalent stress of deviatoric stresses S (N, 3, 3): sigma_vm = sqrt(3/2 S:S)."""
    return np.sqrt(1.5 * np.einsum("nij,nij->n", S, S))


class ReturnMapping(NamedTuple):
    """Result of :func:`radial_return`; all arrays have the leading length N of its input."""

    S: np.ndarray
    """Deviatoric stress on or inside the yield surface, (N, 3, 3)."""
    delta_eps_p: np.ndarray
    """Increment of equivalent plastic strain, (N,), >= 0."""
    sigma_y: np.ndarray
    """Updated yield stress sigma_y + H delta_eps_p, (N,)."""


def radial_return(S_trial, sigma_y, G, H):
    """Radial return onto the von Mises yield surface with linear isotropic hardening.

    Where sigma_vm(S_Tr) > sigma_y:

    .. math::

        \\Delta\\varepsilon^p = \\frac{\\sigma_{vm} - \\sigma_y}{3G + H}             \\quad (12) \\qquad
        \\varepsilon^p \\leftarrow \\varepsilon^p + \\Delta\\varepsilon^p             \\quad (13) \\qquad
        \\Delta\\sigma_y = H \\Delta\\varepsilon^p                                    \\quad (14)

        S^{ij} = r_s S_{Tr}^{ij} \\quad (15), \\qquad r_s = \\frac{\\sigma_y + \\Delta\\sigma_y}{\\sigma_{vm}} \\quad (16)

    Eq. (16) is evaluated with the *updated* yield stress (docs/modelling.md, decision 7): only then does the
    returned stress lie on the hardened yield surface, sigma_vm(S) = sigma_y + H delta_eps_p, with
    sigma_vm(S_Tr) - sigma_vm(S) = 3 G delta_eps_p. Elsewhere nothing changes. The caller adds
    delta_eps_p to eps_p (Eq. 13).

    Parameters
    ----------
    S_trial : (N, 3, 3) elastic trial deviatoric stress.
    sigma_y : (N,) current yield stress.
    G, H : (N,) or scalar shear and hardening moduli.
    """
    sigma_vm = von_mises_stress(S_trial)
    yielding = sigma_vm > sigma_y
    delta_eps_p = np.where(yielding, (sigma_vm - sigma_y) / (3.0 * G + H), 0.0)
    sigma_y_new = sigma_y + H * delta_eps_p
    r_s = np.where(yielding, sigma_y_new / np.where(yielding, sigma_vm, 1.0), 1.0)
    return ReturnMapping(S=r_s[:, None, None] * S_trial, delta_eps_p=delta_eps_p, sigma_y=sigma_y_new)


def released_elastic_energy(S_trial, S_returned, volume, G):
    """Elastic energy a return mapping (Eqs. (15)-(16)) takes out of storage: V (S_tr:S_tr - S:S) / (4G).

    S:S / (4G) is the deviatoric elastic energy per unit volume, so this is the plastic work of the
    return, which the energy ledger books as dissipated. ``volume`` is m / rho (per metre of depth in
    2-D); arrays are (N, 3, 3) and (N,). Returns (N,), J (J/m in 2-D).
    """
    released = np.einsum("nij,nij->n", S_trial, S_trial) - np.einsum("nij,nij->n", S_returned, S_returned)
    return volume * released / (4.0 * G)
