"""Where the energy of a run goes, per body (summary.json): the artificial viscosity's work on the pairs
inside each body and on the pairs between bodies, which add up to the ledger's viscous work (and, in every
snapshot, the first particle by particle), and the energy each body holds beyond its rigid motion
(``vibration_energy``)."""

import numpy as np
import pytest

from helpers import COARSE, DX, ELASTIC_BOUNCE, build_cloud, lattice, rates_of
from sphref.files import io
from sphref.run import diagnostics, simulation
from sphref.scenes.scene_file import load_scene

IMPACT = [*COARSE, "simulation.end_time=0.006"]  # 20 mm, through first contact into the rebound


@pytest.mark.parametrize("wall", ["total-lagrangian", "updated-lagrangian"])
def test_the_viscous_work_inside_each_body_and_between_them_adds_up_to_the_ledgers(coarse_run, wall):
    if wall == "total-lagrangian":  # the scene's own wall: its run to the end time, which other modules share
        summary = coarse_run("plastic-projectile").summary
    else:
        scene = load_scene("plastic-projectile", [*IMPACT, f'bodies.wall.formulation="{wall}"'])
        summary = simulation.run(scene).summary
    inside = {name: measures["viscous_dissipation"] for name, measures in summary["measures"].items()}
    between, total = summary["viscous_work_between_bodies"], summary["energy"]["viscous_work"]
    assert sum(inside.values()) + between == pytest.approx(total, rel=1e-12)
    assert min(inside["wall"], inside["projectile"], between) > 0.01 * total  # each part is booked where it is done


def test_every_snapshot_maps_the_viscous_work_inside_the_bodies_particle_by_particle(coarse_run):
    impact = coarse_run("plastic-projectile")  # the last snapshot is at the end time, as the summary
    summary = impact.summary
    first, *_, last = (io.read_snapshot(path) for path in io.list_snapshots(impact.out_dir / "snapshots"))
    assert not first["viscous_dissipation"].any()  # nothing done at t = 0
    for number, name in enumerate(last["body_names"]):
        booked = last["viscous_dissipation"][last["body"] == number]
        assert booked.sum() == pytest.approx(summary["measures"][str(name)]["viscous_dissipation"], rel=1e-9)
        assert (booked > 0).mean() > 0.5  # a map: shared out over the body's particles, not lumped


def test_a_pair_of_two_bodies_books_its_viscous_power_between_them_and_a_pair_inside_one_to_its_particles():
    x = np.array([[0.0, 0.0], [DX, 0.0], [0.0, 5 * DX], [DX, 5 * DX]])
    v = np.array([[10.0, 0.0], [-10.0, 0.0], [10.0, 0.0], [-10.0, 0.0]])  # each pair approaching, the same way
    body = np.array([0, 1, 0, 0])  # the first pair between bodies, the second inside body 0
    r = rates_of(build_cloud(x, v, body=body), artificial_stress=None)
    assert r.viscous_power > 0
    assert r.viscous_power_between_bodies == pytest.approx(0.5 * r.viscous_power, rel=1e-12)
    np.testing.assert_allclose(r.viscous_power_inside, [0.0, 0.0, 0.25 * r.viscous_power, 0.25 * r.viscous_power],
                               rtol=1e-12)


@pytest.mark.parametrize("counts", [(5, 4), (4, 3, 3)], ids=["2-D", "3-D"])
def test_a_body_in_rigid_motion_holds_no_vibration_energy_and_one_that_deforms_holds_its_own(counts):
    d = len(counts)
    x = lattice(counts)
    omega = np.array([0.0, 0.0, 30.0]) if d == 2 else np.array([12.0, -30.0, 21.0])
    spin = np.cross(np.pad(x, ((0, 0), (0, 3 - d))), omega * -1.0)[:, :d]  # v = omega x r
    rigid = build_cloud(x, spin + np.arange(1, d + 1))
    mask = np.ones(rigid.n, dtype=bool)
    assert abs(diagnostics.vibration_energy(rigid, mask)) <= 1e-12 * diagnostics.kinetic_energy(rigid)

    stretch = np.zeros((d, d))
    stretch[0, 0], stretch[1, 1] = 40.0, -40.0  # an isochoric shape mode, v = (40 x, -40 y): no rigid part
    deforming = build_cloud(x, spin + x @ stretch.T + np.arange(1, d + 1))
    mode = 0.5 * float(np.sum(deforming.m * np.einsum("nk,nk->n", x @ stretch.T, x @ stretch.T)))
    assert diagnostics.vibration_energy(deforming, mask) == pytest.approx(mode, rel=1e-12)


def test_after_the_bodies_part_the_energy_left_ringing_and_taken_by_the_viscosity_account_for_the_lost_rebound(
        coarse_run):
    summary = coarse_run("plastic-projectile", *ELASTIC_BOUNCE).summary
    energy, cor = summary["energy"], summary["coefficient_of_restitution"]
    ringing = sum(measures["vibration_energy"] for measures in summary["measures"].values())
    rebound = cor**2 * energy["initial"]  # the projectile's kinetic energy of translation: all of E0 was that
    lost = energy["viscous_work"] - energy["artificial_stress_work"] - energy["hourglass_work"] + energy["residual"]
    assert summary["separated"] and ringing > 0.01 * energy["initial"]
    assert rebound + ringing + lost == pytest.approx(energy["initial"], rel=1e-9)
