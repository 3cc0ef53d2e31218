"""Short runs of the paper scene on the 20 mm lattice (184 particles): contact, separation, energy.

Never the 10 mm scene to its end time. The longest runs, the 20 mm scene to its end time (about 2400
steps) and the bounce of a projectile that does not yield, are made once for the whole suite
(tests/conftest.py).
"""

import math

import numpy as np
import pytest

from sphref.physics.integrator import RateSettings, evaluate_rates, improved_euler_step, time_step
from sphref.physics.neighbours import NeighbourList
from sphref.physics.plasticity import von_mises_stress
from sphref.run import diagnostics
from sphref.run.simulation import run
from sphref.scenes.particles import build_particles
from sphref.scenes.scene_file import apply_overrides, load_scene, read_raw_scene, scene_from_dict

from helpers import COARSE, ELASTIC_BOUNCE, build_cloud, rate_settings, rates_of

DX = 0.02
H = 1.3 * DX  # smoothing length of the hand-built clouds (tests/helpers.py)
SCENE_H = 1.5 * DX  # smoothing length of the built-in 2-D scenes (sphref.scenes.scene_file.DEFAULT_H_OVER_DX)


def elastic_projectile_scene(overrides):
    """plastic-projectile with the projectile's yield stress removed (both bodies elastic)."""
    raw = apply_overrides(read_raw_scene("plastic-projectile"), COARSE + list(overrides))
    del raw["materials"]["projectile"]["yield_stress"]
    return scene_from_dict(raw)


# --------------------------------------------------------------------------------------------------
# the integrator on its own


def test_improved_euler_is_exact_for_constant_acceleration():
    # two unstressed particles moving together under gravity feel no pair force; Heun's method then
    # integrates x'' = g exactly
    p = build_cloud(np.array([[0.0, 0.0], [DX, 0.0]]), np.array([[3.0, 4.0], [3.0, 4.0]]), dx=DX)
    g = np.array([0.0, -9.81])
    settings = RateSettings(alpha=1.0, beta=2.0, gravity=g, artificial_stress_epsilon=0.3,
                            artificial_stress_exponent=4.0, W_dx=1.0)
    neighbours = NeighbourList(p.h, p.body, skin=0.0)
    t = 0.0
    for _ in range(50):
        record = improved_euler_step(p, settings, 0.3, neighbours)
        t += record.dt
    # dt is the acoustic limit 0.3 h / (c_L + |v|), the same every step
    assert t == pytest.approx(50 * 0.3 * H / (math.sqrt((1.22e10 + 4 * 2.67e9 / 3) / 7850) + 5.0), rel=1e-3)
    expected = np.array([[0.0, 0.0], [DX, 0.0]]) + [3.0 * t, 4.0 * t - 0.5 * 9.81 * t**2]
    np.testing.assert_allclose(p.x, expected, rtol=1e-13)
    np.testing.assert_allclose(p.v, np.tile([3.0, 4.0 - 9.81 * t], (2, 1)), rtol=1e-13)
    assert np.all(p.rho == 7850.0) and np.all(p.S == 0.0)


def _integrate_three_particles(cfl, end_time=2e-5):
    """Three interacting particles (pressure, stress, viscosity, artificial stress all at work) to end_time."""
    x = np.array([[0.0, 0.0], [0.01, 0.0], [0.003, 0.008]])
    v = np.array([[5.0, 1.0], [-3.0, 0.0], [0.0, -2.0]])
    p = build_cloud(x, v, rho=7850.0 * np.array([1.002, 1.0, 0.999]))
    settings = rate_settings(p)
    neighbours = NeighbourList(p.h, p.body, skin=0.0)
    t = 0.0
    while t < end_time * (1 - 1e-12):
        t += improved_euler_step(p, settings, cfl, neighbours, max_dt=end_time - t).dt
    return p


def test_improved_euler_is_second_order():
    # Sec. 2.3's predictor-corrector: errors against a run at cfl 0.005 fall as cfl^2 (the observed order is asserted, not only closeness).
    # Measured slopes: 2.03 (x), 2.2 (v), 2.1 (rho); a first-order corrector would give about 1.
    reference = _integrate_three_particles(0.005)
    cfls = np.array([0.4, 0.2, 0.1, 0.05])
    runs = [_integrate_three_particles(c) for c in cfls]
    for field in ("x", "v", "rho", "S"):
        errors = [np.abs(getattr(p, field) - getattr(reference, field)).max() for p in runs]
        order = np.polyfit(np.log(cfls), np.log(errors), 1)[0]
        assert 1.8 < order < 2.6, f"{field}: observed order {order:.2f}, errors {errors}"


def test_rates_of_a_state_without_pairs():
    p = build_cloud(np.array([[0.0, 0.0]]), np.array([[3.0, 4.0]]), dx=DX)
    r = rates_of(p, gravity=[0.0, -9.81])
    np.testing.assert_array_equal(r.dvdt, [[0.0, -9.81]])
    assert r.drhodt[0] == 0.0 and np.all(r.dSdt == 0.0)


def test_time_step_of_the_initial_scene():
    scene = load_scene("plastic-projectile", COARSE)
    p = build_particles(scene)
    settings = RateSettings.from_scene(scene.simulation, p)
    rates = evaluate_rates(p, p.x, p.v, p.rho, p.S, settings, NeighbourList.for_particles(p, skin=0.0))
    # bodies apart and at rest stress: no force (the total-Lagrangian wall's to round-off), so no force condition
    assert np.abs(rates.dvdt).max() < 1e-6
    with pytest.raises(ValueError, match="total-Lagrangian bodies"):
        evaluate_rates(p, p.x, p.v, p.rho, p.S, settings, NeighbourList(p.h, p.body, skin=0.0))
    # dt = C h / max(c_L + |v|): the wall's c_L = sqrt((K + 4G/3)/rho0) = 1416.91 m/s at rest beats the
    # projectile's 1248.47 + 100 m/s
    c_L_wall = math.sqrt((1.22e10 + 4 * 2.67e9 / 3) / 7850)
    assert time_step(p, rates, 0.3) == pytest.approx(0.3 * SCENE_H / c_L_wall, rel=1e-12)


# --------------------------------------------------------------------------------------------------
# through contact and separation


@pytest.fixture(scope="module")
def bounce(coarse_run):
    """The scene to its end time: contact, rebound and 4.3 ms of flight after the last contact (a run other
    modules read too)."""
    scene = load_scene("plastic-projectile", COARSE)
    return scene, build_particles(scene), coarse_run("plastic-projectile")


def test_coarse_run_separates_with_a_plausible_restitution(bounce):
    scene, initial, result = bounce
    s = result.summary
    assert s["status"] == "completed" and s["error"] is None
    assert all(np.isfinite(column).all() for column in result.history.values())
    p = result.particles
    assert np.isfinite(p.x).all() and np.isfinite(p.v).all() and np.isfinite(p.S).all()
    assert s["separated"] is True
    cor = s["coefficient_of_restitution"]
    assert 0.0 < cor < 1.0
    # the projectile goes back the way it came, at cor * 100 m/s
    v_final = diagnostics.centre_of_mass_velocity(p, p.body_mask("projectile"))
    assert v_final[0] > 0 and abs(v_final[1]) < 1e-6 * abs(v_final[0])
    assert cor == pytest.approx(np.linalg.norm(v_final) / 100.0, rel=1e-12)
    assert result.history["vx_projectile"][0] == -100.0 and result.history["vx_projectile"][-1] > 0


def test_coarse_run_stops_once_separated_for_good(coarse_run):
    # the bounce of a projectile that does not yield, which other modules read too
    s = coarse_run("plastic-projectile", *ELASTIC_BOUNCE).summary
    sim = load_scene("plastic-projectile", [*COARSE, *ELASTIC_BOUNCE]).simulation
    assert s["time"] < sim.end_time
    out_of_contact = s["time"] - s["last_contact_time"]
    assert sim.separation_hold <= out_of_contact <= sim.separation_hold + s["dt_max"]


def test_coarse_run_first_contact_time(bounce):
    # Particle centres: the wall's right column at x = 0.01, the projectile's left column at
    # 0.245 - 0.12 + 0.01 = 0.135. They interact from 2h = 0.06 m apart, after (0.125 - 0.06)/100 s.
    scene, initial, result = bounce
    t_contact = (0.125 - 2 * SCENE_H) / 100.0
    assert t_contact <= result.summary["first_contact_time"] <= t_contact + result.summary["dt_max"]
    contact = result.history["contact"].astype(bool)
    assert not contact[result.history["time"] < t_contact].any() and contact.any()


def test_coarse_run_plasticity(bounce):
    scene, initial, result = bounce
    p, s = result.particles, result.summary
    projectile, wall = p.body_mask("projectile"), p.body_mask("wall")
    assert s["max_plastic_strain"]["projectile"] > 0.0  # Y = 5 MPa yields
    assert s["max_plastic_strain"]["wall"] == 0.0 and np.all(p.eps_p[wall] == 0.0)  # the wall is elastic
    assert s["max_plastic_strain"]["overall"] == s["max_plastic_strain"]["projectile"]
    assert np.all(np.diff(result.history["max_eps_p_projectile"]) >= 0.0)
    # every stored stress is on or inside the yield surface (docs/modelling.md, decision 7); H = 0 keeps sigma_y = Y
    assert np.all(von_mises_stress(p.S[projectile]) <= 5e6 * (1 + 1e-12))
    assert np.all(p.sigma_y[projectile] == 5e6)
    # the fixed rows of the wall have not moved
    assert np.all(p.x[p.fixed] == initial.x[initial.fixed]) and np.all(p.v[p.fixed] == 0.0)


def test_coarse_run_energy_ledger(bounce):
    scene, initial, result = bounce
    h, energy = result.history, result.summary["energy"]
    E0 = energy["initial"]
    assert E0 == pytest.approx(0.5 * 72 * 7850 * DX**2 * 100**2, rel=1e-12)
    for work in ("viscous_work", "plastic_work"):
        assert np.all(h[work] >= 0.0) and np.all(np.diff(h[work]) >= 0.0)
    assert h["plastic_work"][-1] > 0.0
    rebuilt = E0 + h["artificial_stress_work"] + h["hourglass_work"] - h["kinetic"] - h["elastic"] - h["plastic_work"] - h["viscous_work"]
    np.testing.assert_allclose(h["residual"], rebuilt, rtol=0, atol=1e-9 * E0)
    # measured: residual +0.03 % of the initial energy at the end time (viscous work 43 %, plastic 7 %)
    assert abs(energy["residual_fraction"]) < 0.05
    assert np.max(np.abs(h["residual"])) < 0.05 * E0


# --------------------------------------------------------------------------------------------------
# plasticity switched off equals no plasticity


def test_huge_yield_stress_equals_no_yield_stress():
    end = ["simulation.end_time=0.0012"]  # 0.47 ms into contact
    never_yields = run(load_scene("plastic-projectile", COARSE + end + ["materials.projectile.yield_stress=1e30"]))
    elastic = run(elastic_projectile_scene(end))
    assert elastic.history["contact"].any() and elastic.history["elastic"][-1] > 0.0  # the test means something
    assert never_yields.history.keys() == elastic.history.keys()
    for column in elastic.history:
        np.testing.assert_allclose(never_yields.history[column], elastic.history[column], rtol=1e-12, atol=0,
                                   err_msg=column)
    np.testing.assert_allclose(never_yields.particles.S, elastic.particles.S, rtol=1e-12, atol=0)
    assert np.all(never_yields.particles.eps_p == 0.0)
    # whereas the paper's Y = 5 MPa does yield by then, and changes the history
    plastic = run(load_scene("plastic-projectile", COARSE + end))
    assert plastic.history["max_eps_p_projectile"][-1] > 0.0
    assert not np.allclose(plastic.history["kinetic"], elastic.history["kinetic"], rtol=1e-9)


# --------------------------------------------------------------------------------------------------
# the energy ledger of an elastic collision


def test_energy_ledger_of_a_short_elastic_run():
    result = run(elastic_projectile_scene(["simulation.end_time=0.003"]))  # 2.3 ms of contact
    h, E0 = result.history, result.summary["energy"]["initial"]
    before_contact = h["time"] < 0.7e-3
    # free flight: nothing to integrate wrongly, the ledger balances to round-off
    assert np.all(np.abs(h["residual"][before_contact]) <= 1e-12 * E0)
    assert np.all(h["plastic_work"] == 0.0)
    assert np.all(np.diff(h["viscous_work"]) >= 0.0) and h["viscous_work"][-1] > 0.0
    assert h["elastic"].max() > 0.1 * E0  # a real collision: much energy stored elastically
    # measured: residual -1.74 % of E0 at 3 ms (viscous work 25 %, artificial-stress work 3.6 %); the
    # same to 3 digits with cfl 0.15 and 0.075, so it is not a time-integration error (see the report)
    assert np.max(np.abs(h["residual"])) < 0.03 * E0


def test_summary_energy_describes_the_final_state():
    result = run(load_scene("plastic-projectile", COARSE + ["simulation.end_time=0.00125"]))
    assert result.summary["time"] == pytest.approx(1.25e-3)
    final_kinetic = diagnostics.kinetic_energy(result.particles)
    assert result.summary["energy"]["kinetic"] == pytest.approx(final_kinetic, rel=1e-9)
