"""Inputs that used to crash sphref with a traceback, or were accepted and then ran into trouble, are
refused in one line with exit status 2 before anything is written (or end a step that goes
non-finite with exit status 3, as docs/oracle.md says)."""

import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sphref import cli
from helpers import one_error_line

TINY = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=2e-4",
        "--set", "simulation.snapshot_interval=1e-4", "--quiet"]
HUGE = "9" * 400
CHECKOUT = str(Path(cli.__file__).resolve().parents[1])


@pytest.mark.parametrize("assignment, message", [
    (f"simulation.end_time={HUGE}", "simulation.end_time must be a finite number, got an integer of 400 digits"),
    (f"simulation.resolution={HUGE}", "simulation.resolution must be a finite number, got an integer of 400 digits"),
    (f"bodies.projectile.velocity=[-{HUGE}, 0]", "bodies.projectile.velocity[0] must be a finite number"),
    (f"materials.projectile.yield_stress={HUGE}", "materials.projectile.yield_stress must be a finite number"),
    ("bodies.projectile.centre=[1e20, 0.0]", "lies more than 1e+08 particle spacings from the origin"),
    ("bodies.projectile.angle=1e300", "bodies.projectile.angle must be within -360 to 360 degrees"),
    ("bodies.projectile.velocity=[-1e200, 0.0]", "m/s is not below the speed of light"),
    ("materials.wall.shear_modulus=1.22e16", "the Poisson ratio would be -0.999996, below -0.99"),
    ("simulation.resolution=1e10", "simulation.resolution must be at least 1e-9 m (a continuum) and at most 1e9 m"),
])
def test_a_scene_value_that_broke_a_run_is_refused_in_one_line(in_tmp, capsys, assignment, message):
    assert cli.main(["run", "plastic-projectile", *TINY, "--set", assignment]) == 2
    assert message in one_error_line(capsys)
    assert not any(in_tmp.iterdir())


def test_a_scene_nested_too_deep_is_one_line(in_tmp, capsys):
    (in_tmp / "deep.toml").write_text("a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    assert cli.main(["run", "deep.toml", *TINY]) == 2
    assert "deep.toml: its tables or lists are nested too deep to read" in one_error_line(capsys)
    assert cli.main(["run", "plastic-projectile", *TINY, "--set", "simulation.end_time=" + "[" * 100_000]) == 2
    assert "simulation.end_time must be a number" in one_error_line(capsys)
    assert sorted(p.name for p in in_tmp.iterdir()) == ["deep.toml"]


def test_a_scene_beyond_the_memory_it_can_get_is_one_line(in_tmp):
    def two_gigabytes_of_address_space():
        resource.setrlimit(resource.RLIMIT_AS, (2 * 2**30, 2 * 2**30))

    done = subprocess.run([sys.executable, "-m", "sphref", "run", "plastic-projectile", "--set",
                           "simulation.resolution=1e-5", "--set", "simulation.max_particles=1e12", "--quiet"],
                          cwd=in_tmp, capture_output=True, text=True, preexec_fn=two_gigabytes_of_address_space,
                          env={"PATH": "/usr/bin:/bin", "PYTHONPATH": CHECKOUT}, timeout=300)
    assert done.returncode == 2
    assert done.stderr == ("sphref: error: not enough memory for this: lower simulation.resolution or make the "
                           "scene smaller\n")
    assert not any(in_tmp.iterdir())


@pytest.fixture(scope="module")
def snapshot(copy_of_a_run, tmp_path_factory):
    """A state file: the last snapshot of a short run."""
    return copy_of_a_run(tmp_path_factory.mktemp("run") / "run", *TINY) / "snapshots" / "snapshot_00002.npz"


def _spoiled(snapshot, directory, **changes):
    fields = dict(np.load(snapshot))
    for name, change in changes.items():
        fields[name] = change(fields[name].copy())
    path = directory / "spoiled.npz"
    np.savez(path, **fields)
    return path


def _set_first(value):
    def change(array):
        array.reshape(-1)[0] = value
        return array
    return change


def _asymmetric(S):
    S[0, 0, 1] += 1e3
    return S


def _with_trace(S):
    S[0] += 1e3 * np.eye(3)
    return S


@pytest.mark.parametrize("changes, message", [
    ({"G": _set_first(-2.67e9)}, "field 'G' must be positive everywhere"),
    ({"sigma_y": _set_first(-5e6)}, "field 'sigma_y' must be positive everywhere"),
    ({"H": _set_first(-1.0)}, "field 'H' must be zero or positive everywhere"),
    ({"S": _asymmetric}, "field 'S' is not symmetric"),
    ({"S": _with_trace}, "field 'S' is not traceless"),
    ({"h": lambda h: np.array(1e300)}, "field 'h' must be positive and at most 4 dx"),
    ({"dx": lambda dx: np.array(1e300)}, "field 'dx' must lie between 1e-09 and 1e+09 m"),
])
def test_rates_refuses_a_state_that_is_not_physical(in_tmp, capsys, snapshot, changes, message):
    spoiled = _spoiled(snapshot, in_tmp, **changes)
    assert cli.main(["rates", str(spoiled), "--out", "rates.npz"]) == 2
    assert message in one_error_line(capsys)
    assert sorted(p.name for p in in_tmp.iterdir()) == ["spoiled.npz"]


def test_a_step_that_goes_non_finite_is_exit_3_not_the_input_blamed(in_tmp, capsys, snapshot):
    assert cli.main(["step", str(snapshot), "--steps", "1", "--dt", "1e300", "--out", "out.npz"]) == 3
    line = one_error_line(capsys)
    assert line.startswith("sphref: error: step 1 of dt = 1e+300 s failed (") and "too large a time step?" in line
    assert str(snapshot) not in line and not any(in_tmp.iterdir())


def test_compare_refuses_a_corrupt_zip_in_one_line(in_tmp, capsys, snapshot):
    corrupt = in_tmp / "corrupt.npz"
    corrupt.write_bytes(snapshot.read_bytes()[:-200])  # the zip's directory, at its end, is cut off
    assert cli.main(["compare", str(snapshot), str(corrupt)]) == 2
    assert f"'{corrupt}' is not a readable .npz file" in one_error_line(capsys)
    damaged = in_tmp / "damaged.npz"
    data = bytearray(snapshot.read_bytes())
    data[len(data) // 2: len(data) // 2 + 64] = bytes(64)  # inside a member: its CRC no longer matches
    damaged.write_bytes(bytes(data))
    assert cli.main(["compare", str(snapshot), str(damaged)]) == 2
    assert f"'{damaged}' is not a readable .npz file" in one_error_line(capsys)


def test_a_fifo_as_scene_file_is_refused_without_being_read(in_tmp, capsys):
    import os

    os.mkfifo(in_tmp / "scene.toml")  # opening it to read would wait for a writer for ever
    assert cli.main(["run", "scene.toml"]) == 2
    assert one_error_line(capsys) == "sphref: error: scene file 'scene.toml' is not a regular file"
    assert cli.main(["run", "missing.toml"]) == 2
    assert one_error_line(capsys) == "sphref: error: scene file 'missing.toml' does not exist"


@pytest.mark.parametrize("command, flag", [
    (["compare", "{a}", "{a}", "--json", "{taken}"], "--json"),
    (["rates", "{a}", "--out", "{taken}"], "--out"),
])
def test_a_refused_output_file_names_its_own_option(in_tmp, copy_of_a_run, capsys, command, flag):
    copy_of_a_run(in_tmp / "run", *TINY)
    (in_tmp / "taken.txt").write_text("mine")
    snapshot = "run/snapshots/snapshot_00000.npz"
    assert cli.main([part.format(a=snapshot, taken="taken.txt") for part in command]) == 2
    assert one_error_line(capsys) == (f"sphref: error: {flag} 'taken.txt' already exists: pass --overwrite to replace "
                                      f"it, or give {flag} another name")
    assert (in_tmp / "taken.txt").read_text() == "mine"


@pytest.mark.parametrize("command", [
    ["run", "plastic-projectile", "--out", "t\0/"], ["run", "--resume", "r\0"], ["run", "scene\0.toml"],
    ["rates", "state\0.npz", "--out", "rates.npz"], ["compare", "a.npz", "b.npz", "--json", "c\0.json"],
    ["conformance", "check", "suite", "--outputs", "o\0"], ["verify", "--out", "report\0"],
], ids=["run --out", "--resume", "scene", "rates", "compare --json", "conformance --outputs", "verify --out"])
def test_a_path_with_a_nul_character_is_one_line(in_tmp, capsys, command):
    with pytest.raises(SystemExit) as exited:
        cli.main(command)
    assert exited.value.code == 2
    assert "cannot name a file: it holds a NUL character" in one_error_line(capsys)
    assert list(in_tmp.iterdir()) == []
