"""Particles: the SPH state of every body, built from a scene (Cleary 2009, Sec. 3).

Each body is a rectangle (2-D) or box (3-D) filled with particles at the cell centres of a square
(cubic) lattice of spacing dx, rotated by the body's angle about z and moved to its centre. The mass of
a particle is rho_0 dx^d (per unit depth in plane strain).
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from sphref.scene import SceneError


@dataclass
class Particles:
    """State and per-particle constants of all particles.

    Evolving state: x (N, d), v (N, d), rho (N,), S (N, 3, 3); plastic history: eps_p (N,)
    cumulative equivalent plastic strain and sigma_y (N,) current yield stress (inf where elastic).
    Constants: m, body (index into ``body_names``), fixed (held at zero velocity), and the
    material's rho0, c0 = sqrt(K/rho0), c_L = sqrt((K + 4G/3)/rho0), G, H and ``plastic``.
    """

    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    S: np.ndarray
    eps_p: np.ndarray
    sigma_y: np.ndarray
    m: np.ndarray
    body: np.ndarray
    fixed: np.ndarray
    rho0: np.ndarray
    c0: np.ndarray
    c_L: np.ndarray
    G: np.ndarray
    H: np.ndarray
    plastic: np.ndarray
    h: float
    dx: float
    body_names: tuple

    @property
    def n(self):
        return self.x.shape[0]

    @property
    def dim(self):
        return self.x.shape[1]

    def body_mask(self, name):
        return self.body == self.body_names.index(name)


def _rotation(angle_degrees, d):
    theta = np.radians(angle_degrees)
    R = np.eye(d)
    R[:2, :2] = [[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]]
    return R


def _lattice(size, dx):
    """Cell-centre lattice of a box of edge lengths ``size`` centred at the origin, and its integer indices.

    An edge that is not a whole number of dx gets round(edge / dx) particles (at least one), so the
    body's size is represented to within dx/2 (a 250 mm edge at dx = 20 mm has 12 particles, 240 mm).
    """
    counts = [max(1, int(round(edge / dx))) for edge in size]
    index = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), axis=-1).reshape(-1, len(size))
    local = (index + 0.5 - 0.5 * np.asarray(counts)) * dx
    return local, index, counts


def _fixed_rows_mask(index, counts, sides):
    mask = np.zeros(len(index), dtype=bool)
    for side in sides:
        axis, row = {"left": (0, 0), "right": (0, counts[0] - 1),
                     "bottom": (1, 0), "top": (1, counts[1] - 1)}[side]
        mask |= index[:, axis] == row
    return mask


def _check_overlap(positions, dx):
    """Raise SceneError if two bodies have particles closer than the lattice spacing dx.

    Bodies that touch face to face have particles exactly dx apart; anything closer means their
    rectangles overlap.
    """
    names = list(positions)
    for k, name_a in enumerate(names):
        tree = cKDTree(positions[name_a])
        for name_b in names[k + 1:]:
            distance, _ = tree.query(positions[name_b])
            if distance.min() < dx * (1 - 1e-6):
                raise SceneError(f"bodies '{name_a}' and '{name_b}' overlap "
                                 f"(particles {distance.min() / dx:.2f} dx apart; at least 1 dx needed)")


def build_particles(scene):
    """Fill every body of a :class:`sphref.scene.Scene` with particles at rest stress and density."""
    sim = scene.simulation
    d, dx = sim.dimension, sim.resolution
    positions, columns = {}, {key: [] for key in ("x", "v", "body", "fixed", "material")}
    material_names = list(scene.materials)
    for number, (name, body) in enumerate(scene.bodies.items()):
        local, index, counts = _lattice(body.size, dx)
        R = _rotation(body.angle, d)
        x = local @ R.T + np.asarray(body.centre)
        v = np.tile(np.asarray(body.velocity, dtype=float), (len(x), 1))
        arm = x - np.asarray(body.centre)
        v[:, 0] -= body.spin * arm[:, 1]
        v[:, 1] += body.spin * arm[:, 0]
        fixed = _fixed_rows_mask(index, counts, body.fixed_rows)
        v[fixed] = 0.0
        positions[name] = x
        columns["x"].append(x)
        columns["v"].append(v)
        columns["body"].append(np.full(len(x), number))
        columns["fixed"].append(fixed)
        columns["material"].append(np.full(len(x), material_names.index(body.material)))
    _check_overlap(positions, dx)
    material = np.concatenate(columns["material"])

    def per_particle(attribute):
        return np.array([getattr(scene.materials[m], attribute) for m in material_names], dtype=float)[material]

    rho0 = per_particle("density")
    yield_stress = np.array([scene.materials[m].yield_stress or np.inf for m in material_names])[material]
    n = len(material)
    return Particles(
        x=np.concatenate(columns["x"]),
        v=np.concatenate(columns["v"]),
        rho=rho0.copy(),
        S=np.zeros((n, 3, 3)),
        eps_p=np.zeros(n),
        sigma_y=yield_stress.astype(float),
        m=rho0 * dx**d,
        body=np.concatenate(columns["body"]),
        fixed=np.concatenate(columns["fixed"]),
        rho0=rho0,
        c0=per_particle("sound_speed"),
        c_L=per_particle("longitudinal_wave_speed"),
        G=per_particle("shear_modulus"),
        H=per_particle("hardening_modulus"),
        plastic=np.array([scene.materials[m].is_plastic for m in material_names])[material],
        h=sim.h_over_dx * dx,
        dx=dx,
        body_names=tuple(scene.bodies),
    )
