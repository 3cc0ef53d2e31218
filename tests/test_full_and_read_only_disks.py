"""A full disk or a read-only filesystem: one line naming the problem, exit 2, nothing partial left
behind and the old run untouched.

The real cases mount a small tmpfs (root only; skipped elsewhere, where the injected ENOSPC below
still runs)."""

import errno
import json
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest

from sphref import cli
from helpers import file_tree, one_error_line

TINY = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=3e-4",
        "--set", "simulation.snapshot_interval=1e-4", "--quiet"]


@pytest.fixture
def small_disk(tmp_path, monkeypatch):
    """A directory on a tmpfs of its own, and a function to set its size or make it read-only."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if shutil.which("mount") is None or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(disk)],
                                                       capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root); the injected ENOSPC test covers the same paths")

    def remount(options):
        subprocess.run(["mount", "-o", f"remount,{options}", str(disk)], check=True, capture_output=True)

    monkeypatch.chdir(disk)
    yield disk, remount
    monkeypatch.chdir(tmp_path)
    subprocess.run(["umount", "-l", str(disk)], check=True)


def _used_kilobytes(disk):
    usage = os.statvfs(disk)
    return (usage.f_blocks - usage.f_bfree) * usage.f_frsize // 1024


def test_a_run_onto_a_full_disk_leaves_the_old_run_and_nothing_else(small_disk, copy_of_a_run, capsys):
    disk, remount = small_disk
    copy_of_a_run(disk / "run", *TINY)
    before = file_tree(disk)
    remount(f"size={_used_kilobytes(disk) + 100}k")  # room for the scene and a snapshot or two, not for a run
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", "run", "--overwrite"]) == 2
    line = one_error_line(capsys)
    assert "the run could not be written (No space left on device: " in line
    assert "nothing of it was kept, and 'run' is as it was" in line
    assert file_tree(disk) == before


def test_rates_onto_a_full_disk_leaves_no_temporary_file(small_disk, copy_of_a_run, capsys):
    disk, remount = small_disk
    copy_of_a_run(disk / "run", *TINY)
    before = file_tree(disk)
    remount(f"size={_used_kilobytes(disk) + 8}k")
    assert cli.main(["rates", "run/snapshots/snapshot_00003.npz", "--out", "rates.npz"]) == 2
    assert one_error_line(capsys) == "sphref: error: No space left on device: 'rates.npz'"
    assert file_tree(disk) == before


def test_every_command_on_a_read_only_filesystem_is_one_line(small_disk, copy_of_a_run, capsys, monkeypatch):
    disk, remount = small_disk
    copy_of_a_run(disk / "run", *TINY)
    summary = disk / "run" / "summary.json"
    summary.write_text(json.dumps(json.loads(summary.read_text()) | {"status": "interrupted"}))
    before = file_tree(disk)
    remount("ro")
    monkeypatch.setattr(cli, "run_verification", lambda checkout, mode, out_dir: 0)
    snapshot = "run/snapshots/snapshot_00003.npz"
    for args in (["run", "plastic-projectile", *TINY, "--out", "new"], ["run", "--resume", "run", "--quiet"],
                 ["rates", snapshot, "--out", "rates.npz"], ["step", snapshot, "--steps", "1", "--dt", "1e-7",
                                                             "--out", "step.npz"],
                 ["compare", snapshot, snapshot, "--json", "compare.json"],
                 ["sweep", "plastic-projectile", "--param", "materials.projectile.yield_stress", "--values", "1e6",
                  *TINY[:4]],
                 ["verify", "--out", "report"], ["conformance", "write", "suite"]):
        assert cli.main(args) == 2, args
        assert "Read-only file system" in one_error_line(capsys), args
    assert file_tree(disk) == before


def test_a_full_disk_mid_run_is_one_line_and_leaves_nothing(in_tmp, copy_of_a_run, capsys, monkeypatch):
    copy_of_a_run(in_tmp / "run", *TINY)
    before = file_tree(in_tmp)
    real_savez, written = np.savez, []

    def fill_up(path, **arrays):
        written.append(path)
        if len(written) == 3:  # the third snapshot finds the disk full
            raise OSError(errno.ENOSPC, "No space left on device")
        real_savez(path, **arrays)

    monkeypatch.setattr(np, "savez", fill_up)
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", "run", "--overwrite"]) == 2
    assert "the run could not be written (No space left on device: '" in one_error_line(capsys)
    assert file_tree(in_tmp) == before


def test_a_run_that_cannot_write_its_first_snapshot_puts_the_signal_handlers_back(in_tmp, capsys, monkeypatch):
    handlers = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)

    def full(path, **arrays):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez", full)  # snapshot 0, written as the run starts
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", "run"]) == 2
    assert "the run could not be written (No space left on device: '" in one_error_line(capsys)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers  # Ctrl-C still works
    assert not any(in_tmp.iterdir())
