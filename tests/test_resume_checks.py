"""``sphref run --resume`` checks what it resumes: the scene the run began with (a hash of the resolved
scene kept in the run's marker) and every file it reads, before it copies or writes anything."""

import errno
import json
import shutil

import pytest

from sphref import cli
from sphref.files import outputs
from helpers import file_tree, one_error_line

SCENE = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=3e-4",
         "--set", "simulation.snapshot_interval=1e-4", "--quiet"]


@pytest.fixture
def interrupted(copy_of_a_run, in_tmp):
    """A run that looks interrupted after its third snapshot (its summary says so): resumable."""
    cut = copy_of_a_run(in_tmp / "cut", *SCENE)
    summary_path = cut / "summary.json"
    summary_path.write_text(json.dumps(json.loads(summary_path.read_text()) | {"status": "interrupted"}))
    return cut


def test_an_untouched_interrupted_run_resumes(interrupted):
    assert cli.main(["run", "--resume", str(interrupted), "--quiet"]) == 0
    assert json.loads((interrupted / "summary.json").read_text())["status"] == "completed"


def test_a_resume_of_an_edited_scene_is_refused_naming_the_key(interrupted, capsys):
    scene = interrupted / "scene.toml"
    scene.write_text(scene.read_text().replace("yield_stress = 5000000.0", "yield_stress = 6000000.0"))
    before = file_tree(interrupted.parent)
    assert cli.main(["run", "--resume", str(interrupted), "--quiet"]) == 2
    line = one_error_line(capsys)
    assert "is not the scene the run began with (materials.projectile.yield_stress: 5000000.0 then, " \
           "6000000.0 now)" in line
    assert file_tree(interrupted.parent) == before


def test_a_run_without_the_marker_is_not_resumed(interrupted, capsys):
    (interrupted / outputs.MARKER).unlink()
    assert cli.main(["run", "--resume", str(interrupted), "--quiet"]) == 2
    assert "holds no run that this sphref wrote" in one_error_line(capsys)


def _replace_first_row(path, row):
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], row, *lines[2:]]) + "\n")


def _truncate(path):
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])


DAMAGE = {
    "last snapshot truncated": ("snapshots/snapshot_00003.npz", _truncate, "is not a readable .npz file"),
    "last snapshot random bytes": ("snapshots/snapshot_00003.npz",
                                   lambda path: path.write_bytes(bytes(range(256)) * 8), "is not a readable .npz file"),
    "earlier snapshot truncated": ("snapshots/snapshot_00001.npz", _truncate, "is not a readable .npz file"),
    "summary.json truncated": ("summary.json", _truncate, "is damaged (JSONDecodeError)"),
    "summary.json not an object": ("summary.json", lambda path: path.write_text("[1, 2]"), "is damaged (not a JSON object)"),
    "history.csv cut short": ("history.csv", lambda path: path.write_text("\n".join(path.read_text().splitlines()[:2])),
                              "holds 1 rows, not the"),
    "history.csv deleted": ("history.csv", lambda path: path.unlink(), "cannot be read"),
    "history.csv garbage row": ("history.csv", lambda path: _replace_first_row(path, "not,a,number"),
                                "holds a row that is not"),
}


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_damaged_run_directory_is_one_line_naming_the_file(interrupted, capsys, damage):
    name, spoil, message = DAMAGE[damage]
    spoil(interrupted / name)
    before = file_tree(interrupted.parent)
    assert cli.main(["run", "--resume", str(interrupted), "--quiet"]) == 2
    line = one_error_line(capsys)
    assert f"'{interrupted / name}'" in line and message in line
    assert file_tree(interrupted.parent) == before


def test_a_resume_that_cannot_write_beside_the_run_is_one_line(interrupted, capsys, monkeypatch):
    def read_only(source, target, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system", str(target))

    monkeypatch.setattr(shutil, "copytree", read_only)
    before = file_tree(interrupted.parent)
    assert cli.main(["run", "--resume", str(interrupted), "--quiet"]) == 2
    assert f"cannot write beside '{interrupted}': Read-only file system" in one_error_line(capsys)
    assert file_tree(interrupted.parent) == before
