"""Clamp regions, the intact check and the per-body measures that converge (README, "summary.json")."""

import numpy as np
import pytest

from sphref.physics.plasticity import von_mises_stress
from sphref.run import diagnostics, health, observers
from sphref.scenes.particles import build_particles
from sphref.scenes.scene_file import SceneError, load_scene

REGION_CLAMP = ["bodies.wall.fixed_rows=[]", 'bodies.wall.clamped_sides=["bottom", "top"]']
PAPER_CLAMP = ['bodies.wall.fixed_rows=["bottom", "top"]', "bodies.wall.clamped_sides=[]"]


@pytest.mark.parametrize("dx", [0.02, 0.01, 0.005])
def test_the_clamp_region_lies_beyond_a_free_span_of_the_body_size(dx):
    p = build_particles(load_scene("plastic-projectile", [f"simulation.resolution={dx}", *REGION_CLAMP]))
    wall = p.body_mask("wall")
    free, clamp = wall & ~p.fixed, wall & p.fixed
    # the free particles fill exactly the 1.0 m span: cell centres dx/2 inside y = +-0.5 m
    assert p.x[free, 1].min() == pytest.approx(-0.5 + dx / 2) and p.x[free, 1].max() == pytest.approx(0.5 - dx / 2)
    assert np.all(np.abs(p.x[clamp, 1]) > 0.5)
    # one kernel support deep, in whole rows: ceil(2h / dx) = ceil(2.5) = 3 rows of 40 mm / dx at each end
    columns = round(0.04 / dx)
    assert clamp.sum() == 2 * 3 * columns
    assert np.abs(p.x[clamp, 1]).max() == pytest.approx(0.5 + 2.5 * dx)
    assert np.all(p.v[clamp] == 0.0)


def test_a_clamp_is_a_grip_that_never_yields_while_the_paper_rows_are_wall_material():
    region = build_particles(load_scene("plastic-wall", REGION_CLAMP))
    paper = build_particles(load_scene("plastic-wall", PAPER_CLAMP))
    for p, fixed_yield in ((region, False), (paper, True)):
        wall = p.body_mask("wall")
        assert np.all(p.plastic[wall & ~p.fixed])
        assert np.all(p.plastic[wall & p.fixed] == fixed_yield)
        assert np.all(np.isinf(p.sigma_y[wall & p.fixed]) != fixed_yield)
    assert paper.fixed.sum() == 8 and np.allclose(np.abs(paper.x[paper.fixed, 1]), 0.495)


def test_an_explicit_clamp_depth_in_metres_rounds_up_to_whole_rows():
    p = build_particles(load_scene("plastic-projectile", [*REGION_CLAMP, "bodies.wall.clamp_depth=0.041"]))
    assert p.fixed.sum() == 2 * 5 * 4  # 41 mm at 10 mm: 5 rows


@pytest.mark.parametrize("overrides, message", [
    (["bodies.wall.clamp_depth=0.02"], "less than the kernel support"),
    (['bodies.wall.clamped_sides=["up"]'], "clamped_sides entry 'up'"),
    (['bodies.wall.clamped_sides=["top", "top"]'], "names a side twice"),
])
def test_bad_clamps_are_refused_naming_the_key(overrides, message):
    with pytest.raises(SceneError, match=message):
        load_scene("plastic-projectile", REGION_CLAMP[:1] + overrides)


def test_a_left_clamp_extends_the_lattice_to_the_left():
    p = build_particles(load_scene("plastic-projectile", ["bodies.wall.fixed_rows=[]", 'bodies.wall.clamped_sides=["left"]']))
    wall = p.body_mask("wall")
    assert np.all(p.x[wall & p.fixed, 0] < -0.02) and (wall & p.fixed).sum() == 3 * 100


# --------------------------------------------------------------------------------------------------
# the intact check


def test_count_pieces_sees_a_lattice_cut_in_two():
    x = np.stack(np.meshgrid(np.arange(10.0), np.arange(4.0), indexing="ij"), axis=-1).reshape(-1, 2)
    assert diagnostics.count_pieces(x, 2.5) == 1
    cut = x.copy()
    cut[cut[:, 0] >= 5, 0] += 2.0  # a gap of 3 between the columns at x = 4 and x = 7
    assert diagnostics.count_pieces(cut, 2.5) == 2
    assert diagnostics.count_pieces(cut, 3.5) == 1  # a support wider than the gap still bridges it


def _integrity_of(particles, move=None):
    state = observers.RunState(scene=None, particles=particles)
    integrity = health.Integrity(particles, interval=1.0)
    integrity.start(state)
    if move is not None:
        move(particles)
        state.t = 0.5
    integrity.finish(state)
    return integrity.summary(state)


def test_a_body_cut_in_two_is_reported_broken_and_the_others_intact():
    p = build_particles(load_scene("plastic-projectile", ["simulation.resolution=0.02"]))

    def cut_the_wall(p):
        upper = p.body_mask("wall") & (p.x[:, 1] > 0)
        p.x[upper, 1] += 3 * p.h  # more than a kernel support from the lower half

    summary = _integrity_of(p, cut_the_wall)
    assert summary["intact"] == {"wall": False, "projectile": True}
    assert summary["pieces"]["wall"] == 2 and summary["broken_at"]["wall"] == 0.5
    untouched = _integrity_of(build_particles(load_scene("plastic-projectile", ["simulation.resolution=0.02"])))
    assert untouched["intact"] == {"wall": True, "projectile": True}


# --------------------------------------------------------------------------------------------------
# measures that converge


def test_plastic_strain_exceeded_is_a_mass_quantile():
    eps_p = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9])
    m = np.ones(10)
    assert diagnostics.exceeded_by_mass_fraction(eps_p, m, 0.1) == 0.9  # the top tenth of the mass
    assert diagnostics.exceeded_by_mass_fraction(eps_p, m, 0.3) == 0.7
    assert diagnostics.exceeded_by_mass_fraction(eps_p, m, 0.01) == 0.9
    heavy = m.copy()
    heavy[3] = 8.0  # 8 of 17 units of mass sit at 0.3
    assert diagnostics.exceeded_by_mass_fraction(eps_p, heavy, 0.5) == 0.3
    assert diagnostics.mean_plastic_strain(eps_p, heavy) == pytest.approx((4.5 - 0.3 + 8 * 0.3) / 17)


@pytest.fixture(scope="module")
def coarse_plastic_run(coarse_run):
    return coarse_run("plastic-projectile")  # Y = 5 MPa, H = 0 in the projectile; to the end time


def test_measures_of_a_coarse_plastic_run(coarse_plastic_run):
    s = coarse_plastic_run.summary
    projectile, wall = s["measures"]["projectile"], s["measures"]["wall"]
    # the per-body plastic dissipation is the whole ledger's plastic work, all of it in the projectile
    assert projectile["plastic_dissipation"] == pytest.approx(s["energy"]["plastic_work"], rel=1e-12)
    assert projectile["plastic_dissipation"] > 0 and wall["plastic_dissipation"] == 0.0
    assert 0 < projectile["mean_plastic_strain"] < projectile["plastic_strain_exceeded_by_5_percent"]
    assert (projectile["plastic_strain_exceeded_by_5_percent"] <= projectile["plastic_strain_exceeded_by_1_percent"]
            <= s["max_plastic_strain"]["projectile"])
    # the wall bows under the impact: its peak deflection is many particle spacings
    assert wall["peak_displacement"] > 0.05


def test_peak_von_mises_stress_is_a_running_maximum(coarse_plastic_run):
    s, p = coarse_plastic_run.summary, coarse_plastic_run.particles
    projectile, wall = s["measures"]["projectile"], s["measures"]["wall"]
    # the projectile yielded without hardening: the radial return caps its stress at Y = 5e6 Pa
    assert projectile["peak_von_mises_stress"] == pytest.approx(5e6, rel=1e-9)
    # the elastic wall carries far more, and its peak over the run exceeds what it carries at the end
    final = von_mises_stress(p.S[p.body_mask("wall") & ~p.fixed]).max()
    assert wall["peak_von_mises_stress"] > 1.5 * final > 5e6
    assert (wall["peak_von_mises_stress"] >= wall["peak_von_mises_stress_exceeded_by_1_percent"]
            >= wall["peak_von_mises_stress_exceeded_by_5_percent"] > 0)
    # the projectile turns back after it first touches the wall and before it leaves it
    assert s["first_contact_time"] < s["turn_back_time"] <= s["last_contact_time"]
    history = coarse_plastic_run.history
    before = history["time"] < s["turn_back_time"] - 1e-4
    assert np.all(history["vx_projectile"][before] < 0)
