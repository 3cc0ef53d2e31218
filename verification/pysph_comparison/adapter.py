"""Evaluate PySPH's elastic-solid rates once on a sphref state file. Runs in PySPH's own environment.

    python adapter.py STATE.npz OUT.npz

Needs only NumPy and PySPH (sphref is not imported: PySPH may live in another environment). Reads a
2-D, one-body, one-material state file (docs/oracle.md), builds a PySPH particle array from it with
``get_particle_array_elastic_dynamics`` (E and nu from K = rho0 c0^2 and G), and evaluates the
equations of PySPH's ``ElasticSolidsScheme`` (IsothermalEOS, VelocityGradient2D,
MonaghanArtificialStress, ContinuityEquation, MomentumEquationWithStress, MonaghanArtificialViscosity,
HookesDeviatoricStressRate) once with its CubicSpline kernel and the state's h, alpha, beta, epsilon,
n and W(dx). XSPH is left out: it moves positions, not rates. Writes the accelerations, the density
rate, the velocity gradient and the stress rate in the fields and shapes of sphref's rates file.
"""

import sys

import numpy as np
from pysph.base.kernels import CubicSpline
from pysph.sph.solid_mech.basic import ElasticSolidsScheme, get_particle_array_elastic_dynamics
from pysph.tools.sph_evaluator import SPHEvaluator

SYMMETRIC = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _one_value(state, name):
    values = np.unique(state[name])
    if len(values) != 1:
        raise SystemExit(f"adapter: {name} differs between particles; PySPH holds one material per particle array")
    return float(values[0])


def pysph_rates(state):
    if int(state["dimension"]) != 2 or np.any(state["fixed"]) or np.any(state["total_lagrangian"]):
        raise SystemExit("adapter: only 2-D states of free updated-Lagrangian particles")
    rho0, c0, G = (_one_value(state, name) for name in ("rho0", "c0", "G"))
    K = rho0 * c0**2
    E, nu = 9 * K * G / (3 * K + G), (3 * K - 2 * G) / (2 * (3 * K + G))
    x, v, S = state["x"], state["v"], state["S"]
    n = len(x)
    solid = get_particle_array_elastic_dynamics(
        name="solid", x=x[:, 0], y=x[:, 1], u=v[:, 0], v=v[:, 1], rho=state["rho"], m=state["m"],
        h=np.full(n, float(state["h"])),
        constants={"E": E, "nu": nu, "rho_ref": rho0, "wdeltap": float(state["W_dx"]),
                   "n": float(state["artificial_stress_exponent"])})
    for i, j in SYMMETRIC:
        getattr(solid, f"s{i}{j}")[:] = S[:, i, j]
    epsilon = float(state["artificial_stress_epsilon"]) if bool(state["artificial_stress"]) else 0.0
    scheme = ElasticSolidsScheme(elastic_solids=["solid"], solids=[], dim=2, artificial_stress_eps=epsilon,
                                 alpha=float(state["alpha"]), beta=float(state["beta"]))
    equations = scheme.get_equations()
    equations[-1].equations = [eq for eq in equations[-1].equations if type(eq).__name__ != "XSPHCorrection"]
    SPHEvaluator([solid], equations, dim=2, kernel=CubicSpline(dim=2)).evaluate()
    L = np.zeros((n, 3, 3))
    for i in range(2):
        for j in range(2):
            L[:, i, j] = getattr(solid, f"v{i}{j}")
    dSdt = np.zeros((n, 3, 3))
    for i, j in SYMMETRIC:
        dSdt[:, i, j] = dSdt[:, j, i] = getattr(solid, f"as{i}{j}")
    return {"dvdt": np.stack([solid.au, solid.av], axis=1), "drhodt": np.array(solid.arho), "L": L, "dSdt": dSdt,
            "pressure": np.array(solid.p)}


def main(argv):
    state_path, out_path = argv
    with np.load(state_path, allow_pickle=False) as state:
        rates = pysph_rates(dict(state))
    np.savez(out_path, **rates)


if __name__ == "__main__":
    main(sys.argv[1:])
