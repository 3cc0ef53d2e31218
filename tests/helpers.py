"""Helpers shared by the test modules: hand-made particle clouds, rate evaluation, lattices.

Imported by the tests as ``from helpers import ...`` (pytest puts tests/ on sys.path; tests/ has no
__init__.py).
"""

import numpy as np

from sphref.physics.integrator import RateSettings, evaluate_rates
from sphref.physics.kernel import kernel
from sphref.physics.neighbours import NeighbourList
from sphref.scenes.particles import Particles

RHO0 = 7850.0  # docs/modelling.md, decision 1
K = 1.22e10  # Table 1, both bodies
G_PROJECTILE, G_WALL = 2.67e7, 2.67e9  # Table 1 as printed (docs/modelling.md, decision 2)
DX = 0.01
H_OVER_DX = 1.3
C0 = float(np.sqrt(K / RHO0))  # bulk sound speed of Eq. (10), both bodies

# Coarse-run overrides: the 20 mm lattice of the paper scene, 184 particles.
COARSE = ["simulation.resolution=0.02"]
# With COARSE, plastic-projectile with a projectile that never yields (Y = 1e12 Pa), run until it has
# rebounded and separated.
ELASTIC_BOUNCE = ("materials.projectile.yield_stress=1e12", "simulation.end_time=0.03",
                  "simulation.stop_when_separated=true")


def _per_body(values, body):
    return np.asarray([values[b] for b in body], dtype=float)


def build_cloud(x, v, rho=None, S=None, body=None, *, dx=DX, h_over_dx=H_OVER_DX, rho0_of_body=(RHO0, RHO0),
                G_of_body=(G_WALL, G_PROJECTILE), K_of_body=(K, K), fixed=None):
    """A :class:`sphref.scenes.particles.Particles` from explicit arrays.

    Bodies 0 and 1 get the Table 1 moduli (wall, projectile) and by default rho0 = 7850 kg/m^3;
    masses are rho0 dx^d, so a different ``rho0_of_body`` gives the two bodies different masses.
    ``rho`` defaults to rho0, ``S`` to zero.
    """
    x = np.asarray(x, dtype=float)
    n, d = x.shape
    body = np.zeros(n, dtype=int) if body is None else np.asarray(body, dtype=int)
    rho0 = _per_body(rho0_of_body, body)
    rho = rho0.copy() if rho is None else np.asarray(rho, dtype=float)
    S = np.zeros((n, 3, 3)) if S is None else np.asarray(S, dtype=float)
    G, K_b = _per_body(G_of_body, body), _per_body(K_of_body, body)
    return Particles(
        x=x,
        v=np.asarray(v, dtype=float),
        rho=rho,
        S=S,
        eps_p=np.zeros(n),
        sigma_y=np.full(n, np.inf),
        m=rho0 * dx**d,
        body=body,
        fixed=np.zeros(n, dtype=bool) if fixed is None else np.asarray(fixed, dtype=bool),
        rho0=rho0,
        c0=np.sqrt(K_b / rho0),
        c_L=np.sqrt((K_b + 4.0 * G / 3.0) / rho0),
        G=G,
        H=np.zeros(n),
        plastic=np.zeros(n, dtype=bool),
        h=h_over_dx * dx,
        dx=dx,
        body_names=("wall", "projectile"),
    )


def rate_settings(particles, *, alpha=1.0, beta=2.0, artificial_stress=0.3, exponent=4.0, gravity=None):
    """RateSettings for a hand-made cloud; ``artificial_stress=None`` switches Gray et al. (2001) off."""
    return RateSettings(
        alpha=alpha,
        beta=beta,
        gravity=np.zeros(particles.dim) if gravity is None else np.asarray(gravity, dtype=float),
        artificial_stress_epsilon=artificial_stress,
        artificial_stress_exponent=exponent,
        W_dx=float(kernel(particles.dx, particles.h, particles.dim)),
    )


def rates_of(particles, x=None, v=None, rho=None, S=None, **settings_kwargs):
    """evaluate_rates on a fresh (skin-free) neighbour list."""
    p = particles
    return evaluate_rates(
        p,
        p.x if x is None else x,
        p.v if v is None else v,
        p.rho if rho is None else rho,
        p.S if S is None else S,
        rate_settings(p, **settings_kwargs),
        NeighbourList(p.h, p.body, skin=0.0),
    )


def lattice(counts, dx=DX):
    """Cell-centre square/cubic lattice with ``counts`` points per axis, centred on the origin."""
    axes = [(np.arange(c) - 0.5 * (c - 1)) * dx for c in counts]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(counts))




def file_tree(directory):
    """Every file and directory under ``directory``, with the bytes of each file: what a command that
    must leave it as it was is compared by."""
    return {str(path.relative_to(directory)): path.read_bytes() if path.is_file() else None
            for path in sorted(directory.rglob("*"))}


def one_error_line(capsys):
    """The one ``sphref: error:`` line a refused command printed on stderr (asserted to be just that)."""
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sphref: error: "), err
    return err[0]
