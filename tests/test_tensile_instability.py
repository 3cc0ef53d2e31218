"""The evidence for the artificial stress default (README, modelling decision 6).

In the plastic-projectile scene the elastic wall is stretched into a membrane. Without the Gray et
al. (2001) artificial stress it breaks where the projectile strikes it (SPH's tensile instability) and
the projectile goes on through; with it, the wall stays in one piece and throws the projectile back.
Checked at 20 mm resolution, to 9 ms (the wall breaks between 4 and 5 ms at 10 mm).
"""

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from sphref.kernel import SUPPORT_RADIUS_IN_H
from sphref.neighbours import find_pairs
from sphref.scene import load_scene
from sphref.simulation import run


def pieces_of_wall(particles):
    """Number of pieces the wall is in: connected components of the graph of interacting pairs."""
    wall = particles.body_mask("wall")
    x = particles.x[wall]
    pairs = find_pairs(x, particles.h, np.zeros(len(x), dtype=int))
    close = pairs.r_ab < SUPPORT_RADIUS_IN_H * particles.h
    graph = coo_matrix((np.ones(close.sum()), (pairs.i[close], pairs.j[close])), shape=(len(x), len(x)))
    return connected_components(graph, directed=False)[0]


@pytest.fixture(scope="module", params=[False, True], ids=["without", "with"])
def impact(request):
    scene = load_scene("plastic-projectile", ["simulation.resolution=0.02", "simulation.end_time=0.009",
                                              f"simulation.artificial_stress={str(request.param).lower()}"])
    return request.param, run(scene)


def test_artificial_stress_keeps_the_wall_whole_and_the_projectile_rebounds(impact):
    artificial_stress, result = impact
    vx_projectile = result.summary["projectile_velocity_final"][0]
    if artificial_stress:
        assert pieces_of_wall(result.particles) == 1
        assert vx_projectile > 0  # moving back away from the wall
    else:
        assert pieces_of_wall(result.particles) > 1
        assert vx_projectile < 0  # still moving into (through) the wall
