"""Measure the tolerance profiles of ``sphref compare`` and write them to sphref/profiles.json.

``python -m verification.oracle_profiles`` (about a minute). Cases: the two built-in scenes at 20 mm,
each run into its impact (1.5 ms: bodies in contact, the projectile or the wall yielding, the
plastic-projectile wall total-Lagrangian), and a random 3-D state of two boxes in contact, one of
them total-Lagrangian. For each case, the rates (``sphref rates``) and five fixed steps
(``sphref step``, dt = 0.3 of the stable step) are compared, with :mod:`sphref.compare`'s own rows,
against sphref on

- fp64: the same state with its particles in a random order (20 orders), the answers put back
  into the original order: what summing in another order does, sphref's own round-off;
- fp32: the same state with every floating-point input rounded to float32 and back (the answer
  still computed in float64): what a solver that stores its state in float32 must be allowed.

Each profile's tolerance of a row is SAFETY_FACTOR times the largest error measured over the cases,
but at least SAFETY_FACTOR times the unit round-off of its precision; rows in
:data:`sphref.compare.EXACT_ROWS` have tolerance zero. The measured spreads are stored beside the
tolerances.
"""

import copy
import json
import tempfile
from pathlib import Path

import numpy as np

from sphref import io, oracle
from sphref.compare import EXACT_ROWS, compare_rows
from sphref.integrator import RateSettings, evaluate_rates, time_step, total_lagrangian_reference
from sphref.kernel import kernel
from sphref.particles import Particles, build_particles
from sphref.scene import load_scene
from sphref.simulation import run
from sphref.state import PARTICLE_FIELDS, REFERENCE_FIELD, read_state, state_arrays

SAFETY_FACTOR = 10.0
UNIT_ROUNDOFF = {"fp64": 2.0**-53, "fp32": 2.0**-24}
N_PERMUTATIONS = 20
N_STEPS = 5
OUT = Path(__file__).resolve().parents[1] / "sphref" / "profiles.json"


def scene_case(name):
    """The state of a built-in scene at 20 mm, 1.5 ms into its run."""
    scene = load_scene(name, ["simulation.resolution=0.02", "simulation.end_time=0.0015"])
    settings = RateSettings.from_scene(scene.simulation, build_particles(scene))
    return run(scene).particles, settings


def random_3d_case(seed=3):
    """Two 4 x 4 x 3 boxes 1.2 dx apart, the first total-Lagrangian, moved and stressed at random."""
    generator = np.random.default_rng(seed)
    dx, d = 0.01, 3
    axes = [(np.arange(c) - 0.5 * (c - 1)) * dx for c in (4, 4, 3)]
    box = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, d)
    x = np.concatenate([box, box + [5.2 * dx, 0.0, 0.0]])
    n, body = len(x), np.repeat([0, 1], len(box))
    rho0, K, G = 7850.0, 1.22e10, np.where(body == 0, 2.67e9, 2.67e7)
    p = Particles(x=x, v=np.zeros((n, d)), rho=np.full(n, rho0), S=np.zeros((n, 3, 3)), eps_p=np.zeros(n),
                  sigma_y=np.where(body == 1, 5e6, np.inf), m=np.full(n, rho0 * dx**d), body=body,
                  fixed=np.zeros(n, dtype=bool), rho0=np.full(n, rho0), c0=np.full(n, np.sqrt(K / rho0)),
                  c_L=np.sqrt((K + 4 * G / 3) / rho0), G=G, H=np.where(body == 1, 1e8, 0.0), plastic=body == 1,
                  h=1.3 * dx, dx=dx, body_names=("block", "projectile"), total_lagrangian=body == 0)
    reference = total_lagrangian_reference(p, hourglass_coefficient=1.0)
    p.x = x + 0.05 * dx * generator.standard_normal((n, d))
    p.v = np.where(body[:, None] == 1, [-50.0, 0.0, 0.0], 0.0) + generator.standard_normal((n, d))
    p.rho = rho0 * (1 + 1e-3 * generator.standard_normal(n))
    S = 1e7 * generator.standard_normal((n, 3, 3))
    S = 0.5 * (S + S.transpose(0, 2, 1))
    p.S = S - np.einsum("nkk->n", S)[:, None, None] / 3 * np.eye(3)
    settings = RateSettings(alpha=1.0, beta=2.0, gravity=np.array([0.0, 0.0, -9.81]), artificial_stress_epsilon=0.3,
                            artificial_stress_exponent=4.0, W_dx=float(kernel(dx, p.h, d)), reference=reference)
    return p, settings


def permuted(fields, order):
    """State fields with the particles in ``order``."""
    moved = dict(fields)
    for name in (*PARTICLE_FIELDS, REFERENCE_FIELD, "material"):
        if name in fields:
            moved[name] = fields[name][order]
    return moved


def unpermuted(fields, order, n):
    """Per-particle fields (leading length n) put back from ``order`` into the original order; pair
    indices mapped back."""
    back = {}
    for name, value in fields.items():
        if name in ("pair_i", "pair_j"):
            back[name] = order[value]
        elif value.ndim and value.shape[0] == n and not name.startswith("pair_") and value.dtype.kind != "U":
            back[name] = np.empty_like(value)
            back[name][order] = value
        else:
            back[name] = value
    return back


def rounded_to_float32(fields):
    """State fields with every floating-point array rounded to float32 and back to float64."""
    return {name: value.astype(np.float32).astype(np.float64) if value.dtype.kind == "f" else value
            for name, value in fields.items()}


def answers(fields, dt, directory, tag):
    """Rates and the state after N_STEPS fixed steps of the state ``fields``, as two files in ``directory``."""
    io.write_npz(directory / f"{tag}-state.npz", fields)
    particles, settings = read_state(directory / f"{tag}-state.npz")
    terms = oracle.rate_terms(particles, settings)
    oracle.fixed_steps(particles, settings, N_STEPS, dt)
    return terms, state_arrays(particles, settings)


def measure(cases, directory):
    """{profile: {row: largest error}} over the cases."""
    spread = {"fp64": {}, "fp32": {}}

    def record(profile, path_a, path_b):
        for row in compare_rows(path_a, path_b):
            spread[profile][row.field] = max(spread[profile].get(row.field, 0.0), row.error)

    generator = np.random.default_rng(2026)
    for name, (particles, settings) in cases.items():
        fields = state_arrays(particles, settings)
        n = particles.n
        rates = evaluate_rates(particles, particles.x, particles.v, particles.rho, particles.S, settings,
                               oracle.oracle_neighbours(particles))
        dt = time_step(particles, rates, cfl=0.3)
        terms, stepped = answers(fields, dt, directory, name)
        oracle.write_rates(directory / f"{name}-rates.npz", terms, particles.dx)
        io.write_npz(directory / f"{name}-stepped.npz", stepped)
        for k in range(N_PERMUTATIONS):
            order = generator.permutation(n)
            p_terms, p_stepped = answers(permuted(fields, order), dt, directory, f"{name}-permuted")
            oracle.write_rates(directory / "other-rates.npz", unpermuted(p_terms, order, n), particles.dx)
            io.write_npz(directory / "other-stepped.npz", unpermuted(p_stepped, order, n))
            record("fp64", directory / f"{name}-rates.npz", directory / "other-rates.npz")
            record("fp64", directory / f"{name}-stepped.npz", directory / "other-stepped.npz")
        r_terms, r_stepped = answers(rounded_to_float32(fields), dt, directory, f"{name}-float32")
        oracle.write_rates(directory / "other-rates.npz", r_terms, particles.dx)
        io.write_npz(directory / "other-stepped.npz", r_stepped)
        record("fp32", directory / f"{name}-rates.npz", directory / "other-rates.npz")
        record("fp32", directory / f"{name}-stepped.npz", directory / "other-stepped.npz")
    return spread


def profiles(spread):
    return {profile: {
        "description": DESCRIPTIONS[profile],
        "unit_roundoff": UNIT_ROUNDOFF[profile],
        "measured": measured,
        "tolerances": {row: 0.0 if row in EXACT_ROWS else SAFETY_FACTOR * max(error, UNIT_ROUNDOFF[profile])
                       for row, error in measured.items()},
    } for profile, measured in spread.items()}


DESCRIPTIONS = {
    "fp64": f"sphref's own spread under {N_PERMUTATIONS} random particle orders, times {SAFETY_FACTOR:g}",
    "fp32": f"sphref on inputs rounded to float32, times {SAFETY_FACTOR:g}",
}


def main():
    cases = {"plastic-projectile": scene_case("plastic-projectile"), "plastic-wall": scene_case("plastic-wall"),
             "random-3d": random_3d_case()}
    with tempfile.TemporaryDirectory() as directory:
        spread = measure({name: copy.deepcopy(case) for name, case in cases.items()}, Path(directory))
    result = {"generated_by": "python -m verification.oracle_profiles", "safety_factor": SAFETY_FACTOR,
              "cases": list(cases), "steps": N_STEPS, "permutations": N_PERMUTATIONS, "profiles": profiles(spread)}
    io.write_json(OUT, result)
    for profile, measured in spread.items():
        print(profile)
        for row, error in measured.items():
            print(f"  {row:28s} {error:.3e}")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
