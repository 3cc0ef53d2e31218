"""The health checks (sphref/run/health.py): each fires on a run that has gone wrong, the built-in scenes
run without a warning, a projectile that did not rebound has no COR, and summary.json stays valid JSON."""

import json
import re
import types

import numpy as np
import pytest

from sphref.run.health import Health, RunUnstable
from sphref.run.simulation import SimulationError, run
from sphref.scenes.particles import build_particles
from sphref.scenes.scene_file import SceneError, load_scene

COARSE = ["simulation.resolution=0.02"]
FREE_BLOCK = ["bodies.wall.size=[0.04, 0.2]", "bodies.wall.clamped_sides=[]", "simulation.end_time=0.006"]


def _run(scene_name, overrides, tmp_path=None):
    return run(load_scene(scene_name, [*COARSE, *overrides]), out_dir=tmp_path)


def _run_at_1e200_m_per_s(tmp_path):
    """The projectile at 1e200 m/s, a speed a scene refuses (faster than light), set after the scene
    was checked: as a run that blew up would reach it."""
    scene = load_scene("plastic-projectile", COARSE)
    scene.bodies["projectile"].velocity = [-1e200, 0.0]
    return run(scene, out_dir=tmp_path)


@pytest.mark.parametrize("scene_name", ["plastic-projectile", "plastic-wall"])
def test_the_built_in_scenes_run_without_a_warning(coarse_run, scene_name):
    summary = coarse_run(scene_name).summary  # to the scene's end time: a warning may come late
    assert summary["status"] == "completed" and summary["warnings"] == []


def test_without_viscosity_the_run_stops_at_a_negative_density(tmp_path):
    with pytest.raises(SimulationError, match=r"density -?[0-9.e+]+ kg/m\^3 \(not positive\) at step \d+ .* particle \d+"):
        _run("plastic-projectile", ["simulation.alpha=0", "simulation.beta=0"], tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())  # valid JSON, files kept
    assert summary["status"] == "unstable" and "not positive" in summary["error"]
    assert (tmp_path / "history.csv").exists()


def test_a_projectile_at_minus_1e200_m_per_s_stops_at_once_instead_of_hanging(tmp_path):
    with pytest.raises(SimulationError, match="no progress: .* at step 1 "):
        _run_at_1e200_m_per_s(tmp_path)
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "unstable"


def test_a_projectile_that_does_not_rebound_has_no_restitution():
    # a free block in place of the clamped wall is knocked away ahead of the projectile
    summary = _run("plastic-projectile", FREE_BLOCK).summary
    assert summary["separated"] and not summary["rebounded"]
    assert summary["coefficient_of_restitution"] is None
    assert summary["no_restitution_because"] == "the projectile did not rebound: it went on through"
    at_rest = _run("plastic-projectile", ["bodies.projectile.velocity=[0.0, 0.0]", "simulation.end_time=1e-4"]).summary
    assert at_rest["coefficient_of_restitution"] is None
    assert at_rest["no_restitution_because"] == "the projectile had no initial speed"


@pytest.mark.parametrize("limit, expected, warned_until", [
    ("simulation.health_energy_residual=1e-6", r"energy residual [-+][0-9.e-]+ % of the initial energy \(limit 0.0001 %",
     0.0015),
    ("simulation.health_density_ratio=1.01", r"density 1.0[0-9]+ times its reference value .* particle \d+ of body",
     0.0015),
    ("simulation.health_speed_ratio=1.01", r"speed 10[0-9.]+ m/s, 1.0[1-9][0-9]* times the fastest initial speed",
     0.003),
])
def test_a_tight_limit_warns_and_with_health_action_stop_it_stops(limit, expected, warned_until):
    # a free block in place of the wall: its impact compresses both bodies by a few per cent and
    # throws the block's leading particles a little faster than the projectile came in. The limits
    # trip at 0.80, 0.82 and 2.06 ms; the run that warns goes on for most of a millisecond more, over
    # which the warning must not be repeated.
    warned = _run("plastic-projectile", [*FREE_BLOCK, limit, f"simulation.end_time={warned_until}"]).summary
    assert warned["status"] == "completed"
    assert len(warned["warnings"]) == 1 and re.search(expected, warned["warnings"][0]), warned["warnings"]
    with pytest.raises(SimulationError, match=expected):
        _run("plastic-projectile", [*FREE_BLOCK, limit, 'simulation.health_action="stop"'])


def _stub_run(particles, step, t, dt):
    return types.SimpleNamespace(particles=particles, step=step, t=t, record=types.SimpleNamespace(dt=dt))


def test_a_collapsing_time_step_stops_the_run():
    scene = load_scene("plastic-projectile", [*COARSE, "simulation.end_time=1e-4"])
    p = build_particles(scene)
    history = types.SimpleNamespace(rows=[{"step": -1}], initial_energy=1.0)
    health = Health(p, scene.simulation, history, types.SimpleNamespace(broken_at={}, pieces={}))
    health.after_step(_stub_run(p, 1, 1e-6, 1e-6))
    health.after_step(_stub_run(p, 2, 2e-6, 1e-9))  # a thousandth of the first step is still allowed
    with pytest.raises(RunUnstable, match=r"time step 9e-10 s collapsed below 0.001 of the first one .* at step 3"):
        health.after_step(_stub_run(p, 3, 2.001e-6, 9e-10))


def test_a_broken_body_is_a_warning_and_with_health_action_stop_it_stops():
    scene = load_scene("plastic-projectile", COARSE)
    p = build_particles(scene)
    history = types.SimpleNamespace(rows=[{"step": -1}], initial_energy=1.0)
    integrity = types.SimpleNamespace(broken_at={"wall": 4.8e-4, "projectile": None}, pieces={"wall": 3, "projectile": 1})
    health = Health(p, scene.simulation, history, integrity)
    health.after_step(_stub_run(p, 1, 5e-4, 1e-6))
    health.after_step(_stub_run(p, 2, 5.01e-4, 1e-6))  # reported once
    assert health.warnings == ["body 'wall' came apart into 3 pieces (first seen at t = 0.00048 s); sphref has "
                               "no fracture model, so this is numerical fracture"]
    scene.simulation.health_action = "stop"
    with pytest.raises(RunUnstable, match="body 'wall' came apart into 3 pieces"):
        Health(p, scene.simulation, history, integrity).after_step(_stub_run(p, 1, 5e-4, 1e-6))


@pytest.mark.parametrize("key, value, message", [
    ("health_action", '"ignore"', "simulation.health_action 'ignore' is not one of warn, stop"),
    ("health_energy_residual", "0.0", "simulation.health_energy_residual must be greater than 0, got 0.0"),
    ("health_density_ratio", "1.0", "simulation.health_density_ratio must be greater than 1, got 1.0"),
    ("health_speed_ratio", "0.5", "simulation.health_speed_ratio must be greater than 1, got 0.5"),
    ("health_dt_ratio", "1.5", "simulation.health_dt_ratio must be below 1, got 1.5"),
    ("health_max_steps", "0", "simulation.health_max_steps must be greater than 1, got 0"),
])
def test_impossible_health_limits_are_refused(key, value, message):
    with pytest.raises(SceneError, match=message.replace("(", r"\(")):
        load_scene("plastic-projectile", [f"simulation.{key}={value}"])


def test_summary_json_is_valid_when_an_energy_overflows(tmp_path):
    with pytest.raises(SimulationError):
        _run_at_1e200_m_per_s(tmp_path)
    text = (tmp_path / "summary.json").read_text()
    summary = json.loads(text)  # no NaN or Infinity: the strict parser of write_json would have refused them
    assert summary["energy"]["initial"] is None and not np.isnan(summary["time"])
