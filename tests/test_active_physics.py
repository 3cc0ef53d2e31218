"""Each run models only the physics its scene needs, reports it, and times each part of its steps.

Leaving out a term that is identically zero (``simulation.skip_inactive_physics``, on by default)
must change no result beyond round-off: each case runs with it on and off and compares the states.
"""

import numpy as np
import pytest

from sphref.physics.equations import TENSILE_SUBSET_LIMIT
from sphref.run.simulation import run
from sphref.scenes.scene_file import load_scene

COARSE = ["simulation.resolution=0.02"]
FIELDS = ("x", "v", "rho", "S", "eps_p", "sigma_y")
IN_CONTACT = ("simulation.end_time=0.004", "simulation.skip_inactive_physics=true")


def _final_states(coarse_run, scene_name, overrides):
    return tuple(coarse_run(scene_name, *overrides, f"simulation.skip_inactive_physics={skip}")
                 for skip in ("true", "false"))


@pytest.mark.parametrize("scene_name, overrides", [
    ("plastic-projectile", ["simulation.end_time=0.004"]),  # in contact: plasticity, tension, TL wall
    ("plastic-wall", ["simulation.end_time=0.004"]),  # elastic projectile, plastic updated-Lagrangian wall
    ("plastic-projectile", ["simulation.end_time=0.001", "simulation.alpha=0", "simulation.beta=0"]),  # no viscosity
], ids=["plastic-projectile", "plastic-wall", "no-viscosity"])
def test_leaving_out_zero_terms_changes_no_result(coarse_run, scene_name, overrides):
    skipping, computing_all = _final_states(coarse_run, scene_name, overrides)
    for name in FIELDS:
        a, b = getattr(skipping.particles, name), getattr(computing_all.particles, name)
        finite = np.isfinite(b)
        np.testing.assert_array_equal(np.isfinite(a), finite, err_msg=name)
        scale = max(float(np.max(np.abs(b[finite]), initial=0.0)), 1e-300)
        assert np.max(np.abs(a[finite] - b[finite]), initial=0.0) <= 1e-12 * scale, name
    for term in ("viscous_work", "artificial_stress_work", "plastic_work"):
        assert skipping.summary["energy"][term] == pytest.approx(computing_all.summary["energy"][term],
                                                                 rel=1e-10, abs=1e-9), term


def _artificial_stress_terms(coarse_run, end_time):
    """The artificial-stress pair term of the plastic-projectile scene at ``end_time``, on the tensile
    subset (as the solver takes it) and on every pair."""
    from sphref.physics.equations import artificial_stress, artificial_stress_pair_term, pressure, stress_tensor
    from sphref.physics.integrator import RateSettings
    from sphref.physics.neighbours import NeighbourList

    overrides = [f"simulation.end_time={end_time}", "simulation.skip_inactive_physics=true"]
    p = coarse_run("plastic-projectile", *overrides).particles
    settings = RateSettings.from_scene(load_scene("plastic-projectile", [*COARSE, *overrides]).simulation, p)
    pairs = NeighbourList.for_particles(p, skin=0.0).pairs(p.x)
    sigma = stress_tensor(pressure(p.rho, p.rho0, p.c0), p.S)
    R = artificial_stress(sigma, p.rho, settings.artificial_stress_epsilon, p.dim)
    subset = artificial_stress_pair_term(pairs, R, settings.W_dx, 4.0, only_where_tensile=True)
    everywhere = artificial_stress_pair_term(pairs, R, settings.W_dx, 4.0, only_where_tensile=False)
    return pairs, subset, everywhere


@pytest.mark.parametrize("end_time, few_in_tension", [(0.0008, True), (0.004, False)],
                         ids=["first-contact", "in-contact"])
def test_the_artificial_stress_is_left_out_only_where_nothing_is_in_tension(coarse_run, end_time, few_in_tension):
    # just after first contact few pairs have a member in tension and only those are computed; later most
    # have, and then every pair is (a subset would cost more); either way the term is the same
    pairs, subset, everywhere = _artificial_stress_terms(coarse_run, end_time)
    if few_in_tension:
        assert 0 < len(subset.where) <= TENSILE_SUBSET_LIMIT * len(pairs.i)
    else:
        assert subset.where == slice(None)
    expected = np.zeros_like(everywhere.value)
    expected[:, :, subset.where] = subset.value
    np.testing.assert_array_equal(expected, everywhere.value)


def test_the_summary_lists_the_active_physics():
    plastic_projectile = run(load_scene("plastic-projectile", [*COARSE, "simulation.end_time=1e-4"])).summary
    assert plastic_projectile["active_physics"] == {
        "plasticity": ["projectile"], "contact": True, "artificial_viscosity": True, "artificial_stress": True,
        "gravity": False, "total_lagrangian": ["wall"], "skip_inactive_physics": True}
    alone = load_scene("plastic-wall", [*COARSE, "simulation.end_time=1e-4", "simulation.projectile=\"\"",
                                        "simulation.gravity=[0.0, -9.81]", "simulation.alpha=0", "simulation.beta=0",
                                        "simulation.artificial_stress=false"])
    del alone.bodies["projectile"]
    physics = run(alone).summary["active_physics"]
    assert physics == {"plasticity": ["wall"], "contact": False, "artificial_viscosity": False,
                       "artificial_stress": False, "gravity": True, "total_lagrangian": [],
                       "skip_inactive_physics": True}


def test_the_summary_times_each_part_of_the_step(coarse_run):
    summary = coarse_run("plastic-projectile", *IN_CONTACT).summary  # every part of the step is at work in it
    parts = summary["time_per_part"]
    assert {"neighbour search", "momentum, Eq. (6)", "continuity, Eq. (3)", "stress rate, Eqs. (7)-(9)",
            "plasticity, Eqs. (12)-(16)", "total-Lagrangian bodies", "artificial stress",
            "time step and update"} <= set(parts)
    assert sum(part["share"] for part in parts.values()) == pytest.approx(1.0)
    seconds = [part["seconds"] for part in parts.values()]
    assert seconds == sorted(seconds, reverse=True) and all(value > 0 for value in seconds)
