"""The benchmark report's rigid-wall conclusion is read off the runs: it says the viscous share falls under
refinement only for a viscosity whose share fell at every halving of dx."""

import pytest

from verification.benchmarks import report


def summary(viscous_share):
    initial = 100.0
    return {"energy": {"initial": initial, "viscous_work": viscous_share * initial, "plastic_work": 0.0,
                       "artificial_stress_work": 0.0, "residual_fraction": 0.0},
            "measures": {"projectile": {"viscous_dissipation": 0.5 * viscous_share * initial, "vibration_energy": 1.0}},
            "viscous_work_between_bodies": 0.5 * viscous_share * initial, "coefficient_of_restitution": 0.8,
            "intact": {"projectile": True}, "wall_time_s": 1.0}


@pytest.fixture
def shares_by_viscosity(monkeypatch):
    shares = {}

    def finished_cases(runs, setup):
        viscosity = setup.name.removeprefix("elastic-rigid-wall-")
        return {dx: (summary(share), None, None) for dx, share in shares.get(viscosity, {}).items()}

    monkeypatch.setattr(report, "finished_cases", finished_cases)
    return shares


def test_a_share_that_falls_at_every_halving_is_reported_as_falling(shares_by_viscosity):
    shares_by_viscosity["paper"] = {0.01: 0.7, 0.005: 0.5, 0.0025: 0.4}
    text = "\n".join(report.rigid_wall_section("unused"))
    assert "falls at every halving of dx with paper (70.0 → 50.0 → 40.0 %)" in text
    assert "does not fall" not in text


def test_a_share_that_rises_at_one_halving_is_not_reported_as_falling(shares_by_viscosity):
    shares_by_viscosity["paper"] = {0.01: 0.7, 0.005: 0.5, 0.0025: 0.4}
    shares_by_viscosity["reconstructed"] = {0.01: 0.3, 0.005: 0.2, 0.0025: 0.25}
    text = "\n".join(report.rigid_wall_section("unused"))
    assert "does not fall at every halving with reconstructed (30.0 → 20.0 → 25.0 %)" in text
    assert "reconstructed (30.0" not in text.split("does not fall")[0]


def test_no_finished_case_gives_no_conclusion(shares_by_viscosity):
    text = "\n".join(report.rigid_wall_section("unused"))
    assert "No case has finished yet." in text and "halving" not in text.split("log2")[1]
