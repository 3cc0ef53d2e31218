"""The reproduction of the paper runs the paper's method by name, whatever sphref's defaults are."""

import pytest

from sphref.scenes.scene_file import load_scene
from verification.paper.studies import STUDIES


@pytest.mark.parametrize("study", STUDIES, ids=lambda study: study.name)
def test_every_study_of_the_reproduction_names_the_papers_viscosity(study):
    assert 'simulation.viscosity="paper"' in study.overrides  # named, not left to the default
    scene = load_scene(study.scene, [f"{study.param}={study.values[0]}", *study.overrides])
    assert scene.simulation.viscosity == "paper"
