"""Shared fixtures of the fast test suite.

The suite must stay fast (about five minutes on two cores, README) and must never run a paper scene at
10 mm to its end time: runs use the 20 mm lattice (184 particles) and short end times.

Hand-made particle clouds are built with :func:`make_particles`, a session-scoped factory fixture, so
that hypothesis tests can use it (function-scoped fixtures do not mix with ``@given``).

Runs that several tests need are made once per session: :func:`coarse_run` (a built-in scene on
the 20 mm lattice, read-only) and :func:`copy_of_a_run` (the directory of a short ``sphref run``,
copied for each test).
"""

import contextlib
import functools
import io
import shutil
import types

import pytest
from hypothesis import HealthCheck, settings

from helpers import COARSE, build_cloud, lattice, rates_of
from sphref import cli
from sphref.run.simulation import run
from sphref.scenes.scene_file import load_scene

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


@pytest.fixture(scope="session")
def coarse_run(tmp_path_factory):
    """Factory: coarse_run(scene_name, *overrides) -> the built-in scene on the 20 mm lattice with
    ``overrides`` (none: the scene to its end time): the ``summary``, ``history`` and ``particles`` of
    its RunResult, and ``out_dir``, the run's directory (snapshots, history.csv, summary.json).

    Each runs once per session and tests in several modules read the same run, so no test may change
    the result or the files (copy the directory first).
    """

    @functools.cache
    def run_once(scene_name, *overrides):
        out_dir = tmp_path_factory.mktemp(scene_name)
        result = run(load_scene(scene_name, [*COARSE, *overrides]), out_dir=out_dir)
        return types.SimpleNamespace(**vars(result), out_dir=out_dir)

    return run_once


@pytest.fixture(scope="session")
def copy_of_a_run(tmp_path_factory):
    """Factory: copy_of_a_run(destination, *args) -> destination, a copy of the directory that
    ``sphref run plastic-projectile ARGS`` wrote. Each ARGS runs once per session (most of a short
    run's time is its figures); every test gets its own copy, to change or to write beside."""

    @functools.cache
    def run_once(*args):
        out_dir = tmp_path_factory.mktemp("run") / "run"
        with contextlib.redirect_stdout(io.StringIO()):  # its summary is no test's to read
            assert cli.main(["run", "plastic-projectile", *args, "--out", str(out_dir)]) == 0
        return out_dir

    def copy(destination, *args):
        return shutil.copytree(run_once(*args), destination)

    return copy


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """Run in an empty temporary directory, so that a default ``runs/`` never lands in the checkout."""
    monkeypatch.chdir(tmp_path)
    return tmp_path
