"""Shared fixtures of the fast test suite.

The suite must stay fast (well under three minutes on two cores) and must never run a paper scene at
10 mm to its end time: runs use the 20 mm lattice (184 particles) and short end times.

Hand-made particle clouds are built with :func:`make_particles`, a session-scoped factory fixture, so
that hypothesis tests can use it (function-scoped fixtures do not mix with ``@given``).
"""

import pytest
from hypothesis import HealthCheck, settings

from helpers import build_cloud, lattice, rates_of

# One profile for the whole suite: modest example counts, no deadline (the machine is shared, and a
# wall-clock deadline would make the suite's outcome depend on the load).
settings.register_profile(
    "sphref-fast", max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough", max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)  # pytest --hypothesis-profile=thorough, for a long hunt; not part of the fast suite
settings.load_profile("sphref-fast")


@pytest.fixture(scope="session")
def make_particles():
    """Factory: make_particles(x, v, rho=None, S=None, body=None, ...) -> Particles."""
    return build_cloud


@pytest.fixture(scope="session")
def rates():
    """Factory: rates(particles, x=None, v=None, rho=None, S=None, alpha=..., artificial_stress=...) -> Rates."""
    return rates_of


@pytest.fixture(scope="session")
def make_lattice():
    return lattice


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """Run in an empty temporary directory, so that a default ``runs/`` never lands in the checkout."""
    monkeypatch.chdir(tmp_path)
    return tmp_path
