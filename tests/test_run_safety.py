"""A run never destroys another run, bad input is refused before any file is written, and SIGINT,
SIGTERM and SIGKILL leave either the previous complete run or a consistent new one."""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sphref import cli
from sphref.files import io

TINY = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=0.0005", "--quiet"]
LONG = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=1.0",
        "--set", "simulation.snapshot_interval=2e-4", "--quiet"]


def _files(directory):
    return {path.relative_to(directory): path.read_bytes() for path in sorted(directory.rglob("*")) if path.is_file()}


def _one_error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sphref: error: "), err
    return err[0]


def test_an_existing_run_is_refused_and_kept(in_tmp, copy_of_a_run, capsys):
    before = _files(copy_of_a_run(in_tmp / "old", *TINY))
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", "old"]) == 2
    assert "'old' already holds files: pass --overwrite" in _one_error_line(capsys)
    # a scene refused even with --overwrite (the bodies overlap) touches nothing either
    overlapping = ["--set", "bodies.projectile.centre=[0.0, 0.0]", "--overwrite"]
    assert cli.main(["run", "plastic-projectile", *TINY, *overlapping, "--out", "old"]) == 2
    assert "overlap" in _one_error_line(capsys)
    assert _files(in_tmp / "old") == before
    assert sorted(p.name for p in in_tmp.iterdir()) == ["old"]  # no scratch directory left behind


def test_overwrite_replaces_the_old_run_as_a_whole(in_tmp):
    assert cli.main(["run", "plastic-projectile", *TINY, "--set", "simulation.snapshot_interval=1e-4",
                     "--out", "old"]) == 0
    assert len(io.list_snapshots(in_tmp / "old" / "snapshots")) == 6
    assert cli.main(["run", "plastic-projectile", *TINY, "--set", "simulation.end_time=2e-4", "--out", "old",
                     "--overwrite"]) == 0
    assert len(io.list_snapshots(in_tmp / "old" / "snapshots")) == 1  # none of the old run's is left
    summary = json.loads((in_tmp / "old" / "summary.json").read_text())
    assert summary["time"] == pytest.approx(2e-4)
    assert sorted(p.name for p in in_tmp.iterdir()) == ["old"]


@pytest.mark.parametrize("setup, args, message", [
    ("binary", ["run", "scene.toml"], "scene file 'scene.toml' is not UTF-8 text"),
    ("utf16", ["run", "scene.toml"], "scene file 'scene.toml' is not UTF-8 text"),
    ("directory", ["run", "scene.toml"], "scene file 'scene.toml' is a directory"),
    ("file", ["run", "plastic-projectile", "--out", "afile"], "'afile' is a file, not a directory"),
    ("file", ["run", "plastic-projectile", "--out", "afile/run"], "cannot write to 'afile/run': Not a directory"),
    (None, ["run", "plastic-projectile", "--set", "simulation.alpha=inf"], "simulation.alpha must be a finite number"),
    (None, ["run", "plastic-projectile", "--set", "simulation.beta=-inf"], "simulation.beta must be a finite number"),
    (None, ["run", "plastic-projectile", "--set", "simulation.artificial_stress_epsilon=inf"],
     "simulation.artificial_stress_epsilon must be a finite number"),
    (None, ["run", "plastic-projectile", "--set", "simulation.gravity=[0.0, inf]"],
     r"simulation.gravity[1] must be a finite number"),
    (None, ["run", "plastic-projectile", "--set", "bodies.projectile.spin=inf"],
     "bodies.projectile.spin must be a finite number"),
    (None, ["run", "plastic-projectile", "--set", "bodies.projectile.angle=-inf"],
     "bodies.projectile.angle must be a finite number"),
    (None, ["run", "plastic-projectile", "--set", "simulation.resolution=1e-6"],
     "the scene would have about 6.75e+10 particles at simulation.resolution = 1e-06 m, more than "
     "simulation.max_particles = 1e+06"),
])
def test_bad_input_is_one_line_and_exit_2_before_any_file_is_written(in_tmp, capsys, setup, args, message):
    scene = in_tmp / "scene.toml"
    if setup == "binary":
        scene.write_bytes(b"\x00\x01\xfe\xff")
    elif setup == "utf16":
        scene.write_bytes('name = "x"\n'.encode("utf-16"))
    elif setup == "directory":
        scene.mkdir()
    elif setup == "file":
        (in_tmp / "afile").write_text("not a directory")
    before = sorted(p.name for p in in_tmp.iterdir())
    assert cli.main([*args, "--quiet"]) == 2
    assert message in _one_error_line(capsys)
    assert sorted(p.name for p in in_tmp.iterdir()) == before


def test_the_snapshot_listing_skips_what_a_killed_write_left(tmp_path):
    for name in ("snapshot_00000.npz", "snapshot_00001.tmp.npz", "snapshot_00001.npz", "snapshot_x.npz"):
        (tmp_path / name).write_bytes(b"")
    assert [p.name for p in io.list_snapshots(tmp_path)] == ["snapshot_00000.npz", "snapshot_00001.npz"]


def _start(out, *extra):
    """``sphref run`` in a child process, importing the same sphref as these tests."""
    checkout = str(Path(cli.__file__).resolve().parents[1])
    return subprocess.Popen([sys.executable, "-m", "sphref.cli", "run", "plastic-projectile", *LONG, "--out", out,
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": checkout})


def _wait_for_snapshots(directory, count, process, timeout=120):
    """Until the run has written ``count`` snapshots, then a random moment more (up to 0.3 s), so that
    a signal sent next may land anywhere in a step, a snapshot write or the history's."""
    deadline = time.monotonic() + timeout
    while len(io.list_snapshots(directory / "snapshots")) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the run wrote no snapshots"
        time.sleep(0.05)
    time.sleep(random.uniform(0.0, 0.3))


@pytest.mark.parametrize("signal_number, exit_status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_sigint_and_sigterm_end_a_run_cleanly(in_tmp, signal_number, exit_status):
    process = _start("run")
    _wait_for_snapshots(in_tmp / "run.running", 3, process)
    process.send_signal(signal_number)
    out, err = process.communicate(timeout=120)
    assert process.returncode == exit_status
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sphref: interrupted by {signal_number.name} at t = "), err
    summary = json.loads((in_tmp / "run" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["interrupted_by"] == signal_number.name
    assert 4e-4 <= summary["time"] < 1.0
    history = io.read_history(in_tmp / "run" / "history.csv")
    assert history["time"][-1] == pytest.approx(summary["time"])  # the history reaches the interruption
    assert (in_tmp / "run" / "frames.png").is_file() and not (in_tmp / "run.running").exists()


def test_sigkill_leaves_the_previous_run_whole(in_tmp, copy_of_a_run):
    before = _files(copy_of_a_run(in_tmp / "run", *TINY))
    process = _start("run", "--overwrite")
    _wait_for_snapshots(in_tmp / "run.running", 2, process)
    process.kill()
    process.communicate(timeout=60)
    assert _files(in_tmp / "run") == before
    # the next run clears what the killed one left, and its snapshots load
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", "run", "--overwrite"]) == 0
    assert not (in_tmp / "run.running").exists()
    snapshots = [io.read_snapshot(p) for p in io.list_snapshots(in_tmp / "run" / "snapshots")]
    assert snapshots and all(np.isfinite(s["x"]).all() for s in snapshots)


def test_an_interrupted_run_resumes_bit_for_bit(in_tmp, capsys):
    scene = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=0.004",
             "--set", "materials.projectile.yield_stress=1e5",
             "--set", "simulation.snapshot_interval=2e-4", "--quiet"]
    assert cli.main(["run", "plastic-projectile", *scene, "--out", "whole"]) == 0
    checkout = str(Path(cli.__file__).resolve().parents[1])
    process = subprocess.Popen([sys.executable, "-m", "sphref.cli", "run", "plastic-projectile", *scene, "--out",
                                "cut"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": checkout})
    _wait_for_snapshots(in_tmp / "cut.running", 12, process)  # well into the impact, well before its end
    process.send_signal(signal.SIGINT)
    process.communicate(timeout=120)
    assert process.returncode == 130
    cut = json.loads((in_tmp / "cut" / "summary.json").read_text())
    assert cut["status"] == "interrupted" and cut["time"] < 0.004
    capsys.readouterr()
    assert cli.main(["run", "--resume", "cut", "--quiet"]) == 0
    whole, resumed = (json.loads((in_tmp / name / "summary.json").read_text()) for name in ("whole", "cut"))
    timing = {"wall_time_s", "us_per_particle_step", "time_per_part"}
    assert {k: v for k, v in resumed.items() if k not in timing} == {k: v for k, v in whole.items() if k not in timing}
    assert (in_tmp / "cut" / "history.csv").read_text() == (in_tmp / "whole" / "history.csv").read_text()
    snapshots = [io.list_snapshots(in_tmp / name / "snapshots") for name in ("whole", "cut")]
    assert len(snapshots[0]) == len(snapshots[1]) == 21
    for a, b in zip(*snapshots):
        first, second = io.read_snapshot(a), io.read_snapshot(b)
        for field in (*io.SNAPSHOT_FIELDS, "viscous_dissipation"):
            np.testing.assert_array_equal(first[field], second[field])
    # a run that has ended by itself is not resumed again
    assert cli.main(["run", "--resume", "cut", "--quiet"]) == 2
    assert "holds a run that ended by itself (status completed): nothing to resume" in _one_error_line(capsys)


def test_every_observer_state_survives_a_snapshot(coarse_run, tmp_path):
    # a coarse run gives each observer a state worth keeping (at 6 ms the projectile has turned back
    # and is still in contact); a fresh observer restored from the snapshot's run_state must hold the
    # same. The observers write in the run's directory, so they get a copy of the shared one.
    from sphref.run import health, measures, progress, records
    from sphref.run.health import Health
    from sphref.scenes.particles import build_particles
    from sphref.scenes.scene_file import load_scene

    scene = load_scene("plastic-projectile", ["simulation.resolution=0.02"])
    run_dir = shutil.copytree(coarse_run("plastic-projectile").out_dir, tmp_path / "run")
    at_6_ms = io.list_snapshots(run_dir / "snapshots")[6]
    stored = io.read_run_state(at_6_ms)
    p = build_particles(scene)
    history = records.History(p, run_dir, 1e-4, resuming=True)
    integrity = health.Integrity(p, 1e-3)
    fresh = [measures.Contact(p, scene.simulation), history, integrity, Health(p, scene.simulation, history, integrity),
             measures.Measures(p), progress.StepStatistics(),
             records.Snapshots(run_dir, 1e-3, dict, settings=None, observer_fields=dict)]
    snapshot = io.read_snapshot(at_6_ms)
    for observer in fresh:
        observer.restore_fields(snapshot)
        for name, array in observer.snapshot_fields().items():  # the per-particle maps a snapshot holds
            np.testing.assert_array_equal(array, snapshot[name])
            assert array.any(), name
        saved = stored["observers"][type(observer).__name__]
        assert saved, type(observer).__name__  # each has something to keep
        observer.restore(saved)
        restored = observer.state()
        for key, value in saved.items():
            if key == "wall_time":
                continue  # the clock runs on
            if isinstance(value, np.ndarray):
                np.testing.assert_array_equal(restored[key], value)
                assert value.any()
            else:
                assert restored[key] == value, (type(observer).__name__, key)


@pytest.mark.parametrize("key, value, ratio", [("bulk_modulus", "-1e9", "12.6"), ("shear_modulus", "-1e9", "0.542")])
def test_impossible_moduli_name_the_poisson_ratio_they_imply(in_tmp, capsys, key, value, ratio):
    assert cli.main(["run", "plastic-projectile", "--set", f"materials.wall.{key}={value}", "--quiet"]) == 2
    line = _one_error_line(capsys)
    assert f"materials.wall: {key} must be a positive finite number" in line
    assert f"Poisson ratio of {ratio}, outside the physical range -1 to 0.5" in line


def test_an_unreadable_scene_and_an_unwritable_out_are_one_line(in_tmp, capsys, monkeypatch):
    # (as root, file permissions do not stop a read or a write, so the refusals are simulated)
    (in_tmp / "scene.toml").write_text('name = "x"\n')
    real_read_text = Path.read_text

    def refuse_the_scene(path, *args, **kwargs):
        if path.name == "scene.toml":
            raise PermissionError(13, "Permission denied")
        return real_read_text(path, *args, **kwargs)

    monkeypatch.setattr(Path, "read_text", refuse_the_scene)
    assert cli.main(["run", "scene.toml", "--quiet"]) == 2
    assert "scene file 'scene.toml' cannot be read: Permission denied" in _one_error_line(capsys)
    monkeypatch.undo()
    real_mkdir = Path.mkdir

    def refuse_to_create(path, *args, **kwargs):
        if "locked" in str(path):
            raise PermissionError(13, "Permission denied")
        return real_mkdir(path, *args, **kwargs)

    monkeypatch.setattr(Path, "mkdir", refuse_to_create)
    assert cli.main(["run", "plastic-projectile", "--out", "locked/run", "--quiet"]) == 2
    assert "cannot write to 'locked/run': Permission denied" in _one_error_line(capsys)


def test_a_scene_at_rest_runs_and_says_it_has_no_restitution(in_tmp, capsys):
    at_rest = ["--set", "bodies.projectile.velocity=[0.0, 0.0]", "--set", "simulation.resolution=0.02",
               "--set", "simulation.end_time=1e-4", "--quiet"]
    assert cli.main(["run", "plastic-projectile", *at_rest, "--out", "rest"]) == 0
    out = capsys.readouterr().out
    assert "coefficient of restitution  none: the projectile had no initial speed" in out
    assert "(the initial energy is zero)" in out


@pytest.mark.parametrize("args, message", [
    (["run", "--bogus"], "unrecognized arguments: --bogus (see `sphref --help`)"),
    (["sweep", "plastic-projectile"], "the following arguments are required: --param, --values"),
    (["sweep", "plastic-projectile", "--param", "x", "--values", "1", "--workers", "two"], "invalid int value: 'two'"),
])
def test_a_usage_error_is_one_line_and_exit_2(in_tmp, capsys, args, message):
    with pytest.raises(SystemExit) as stopped:
        cli.main(args)
    assert stopped.value.code == 2
    assert message in _one_error_line(capsys)
