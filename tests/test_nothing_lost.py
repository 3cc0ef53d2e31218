"""No command deletes or replaces what sphref did not write: ``--overwrite`` replaces only a directory
holding sphref's marker of the same kind, scene names stay one directory name, and an ``--out`` never
lands inside another output or on the current directory (sphref/files/outputs.py)."""

import json
import os
import signal
import threading

import pytest

from sphref import cli
from sphref.files import io, outputs
from helpers import file_tree, one_error_line

TINY = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=2e-4",
        "--set", "simulation.snapshot_interval=1e-4", "--quiet"]


def _user_directory(path):
    path.mkdir(parents=True)
    (path / "thesis.tex").write_text("years of work")
    (path / "data").mkdir()
    (path / "data" / "measurements.csv").write_text("1,2,3\n")
    return path


@pytest.fixture
def old_run(copy_of_a_run, in_tmp):
    return copy_of_a_run(in_tmp / "runs" / "old", *TINY)


def test_overwrite_keeps_a_directory_sphref_did_not_write(in_tmp, capsys):
    _user_directory(in_tmp / "mine")
    before = file_tree(in_tmp)
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", "mine", "--overwrite"]) == 2
    assert "'mine' holds files sphref did not write as a run: --overwrite replaces only a run" in one_error_line(capsys)
    assert file_tree(in_tmp) == before


def test_overwrite_replaces_a_run_sphref_wrote(old_run, capsys):
    assert outputs.kind_of(old_run) == "run"
    (old_run / "snapshots" / "snapshot_00001.npz").unlink()  # so that the replacement can be told apart
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", str(old_run), "--overwrite"]) == 0
    assert len(io.list_snapshots(old_run / "snapshots")) == 3
    assert sorted(p.name for p in old_run.parent.iterdir()) == ["old"]


@pytest.mark.parametrize("name, problem", [
    ("", "is empty"), ("/abs/path", "holds a path separator"), ("../escape", "holds a path separator"),
    ("line\nbreak", "holds a control character"), (".", "is '.'"), ("..", "is '..'"),
])
def test_a_scene_name_that_is_not_one_directory_name_is_refused(old_run, in_tmp, capsys, name, problem):
    (in_tmp / "runs" / "notes.txt").write_text("a user's file among the runs")
    before = file_tree(in_tmp)
    assert cli.main(["run", "plastic-projectile", *TINY, "--set", f"name={json.dumps(name)}", "--overwrite"]) == 2
    assert f"cannot name a directory: it {problem}" in one_error_line(capsys)
    assert file_tree(in_tmp) == before


def test_a_body_name_that_is_not_one_file_name_is_refused(in_tmp, capsys):
    scene = in_tmp / "scene.toml"
    scene.write_text(cli.builtin_scene_text("plastic-projectile").replace("[bodies.wall]", '[bodies."a/b"]'))
    assert cli.main(["run", str(scene), *TINY]) == 2
    assert "body name 'a/b' cannot name a file: it holds a path separator" in one_error_line(capsys)


@pytest.mark.parametrize("args", [["run", "plastic-projectile", *TINY, "--out", "."],
                                  ["run", "plastic-projectile", *TINY, "--out", "..", "--overwrite"],
                                  ["conformance", "write", "."], ["verify", "--out", "."]])
def test_the_current_directory_is_never_an_output(in_tmp, capsys, args):
    (in_tmp / "keep.txt").write_text("mine")
    before = file_tree(in_tmp)
    assert cli.main(args) == 2
    assert "is the current directory or holds it" in one_error_line(capsys)
    assert file_tree(in_tmp) == before


def test_an_output_inside_another_run_is_refused_and_the_run_still_exports_and_resumes(old_run, capsys):
    pytest.importorskip("meshio", reason="the export needs meshio: pip install '.[vtk]'")
    inside = old_run / "snapshots" / "snapshot_00099.npz"
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", str(inside)]) == 2
    assert f"lies inside a run sphref wrote ('{old_run}')" in one_error_line(capsys)
    assert not inside.exists()
    inside.mkdir()  # made by hand: the snapshot listing still skips it
    assert len(io.list_snapshots(old_run / "snapshots")) == 3
    assert cli.main(["export", str(old_run), "--format", "vtu"]) == 0
    assert not (old_run / "vtk.partial").exists()


def test_a_leftover_beside_the_output_is_cleared_only_if_sphref_wrote_it(in_tmp, capsys):
    _user_directory(in_tmp / "run.running")  # a user's directory that happens to have that name
    before = file_tree(in_tmp)
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", "run"]) == 2
    assert "'run.running' is in the way and sphref did not write it" in one_error_line(capsys)
    assert file_tree(in_tmp) == before
    (in_tmp / "old.running").mkdir()  # an empty one, as a run killed before its marker leaves
    (in_tmp / "new.running").mkdir()
    outputs.write_marker(in_tmp / "new.running", "run")
    for name in ("old", "new"):
        assert cli.main(["run", "plastic-projectile", *TINY, "--out", name]) == 0
        assert not (in_tmp / f"{name}.running").exists() and outputs.kind_of(in_tmp / name) == "run"


def test_a_run_does_not_replace_files_that_appeared_in_its_output_while_it_ran(in_tmp):
    scratch = outputs.prepare(in_tmp / "out", "run", overwrite=True, suffix=".running")
    _user_directory(in_tmp / "out")  # the user made it meanwhile
    with pytest.raises(outputs.OutputError, match=r"holds files sphref did not write as a run.*the new output is in"):
        outputs.install(scratch, in_tmp / "out", overwrite=True)
    assert (in_tmp / "out" / "thesis.tex").read_text() == "years of work" and scratch.is_dir()


@pytest.fixture
def default_sigint():
    """Ctrl-C raises KeyboardInterrupt, even where these tests were started with SIGINT ignored (a shell
    ignores it in the commands it starts in the background)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize("first_rename", [True, False])
def test_a_signal_during_the_install_leaves_the_new_output_whole(in_tmp, monkeypatch, default_sigint, first_rename):
    old = outputs.prepare(in_tmp / "out", "run", overwrite=False, suffix=".running")
    (old / "what.txt").write_text("old")
    outputs.install(old, in_tmp / "out", overwrite=False)
    new = outputs.prepare(in_tmp / "out", "run", overwrite=True, suffix=".running")
    (new / "what.txt").write_text("new")
    real_replace, calls = os.replace, []

    def replace_and_be_interrupted(source, target):
        calls.append(source)
        real_replace(source, target)
        if (len(calls) == 1) == first_rename:  # Ctrl-C between the renames, or right after the second
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(outputs.os, "replace", replace_and_be_interrupted)
    other_thread = threading.Event()  # a second thread, as a progress bar's: it may be the one the signal reaches
    threading.Thread(target=other_thread.wait, daemon=True).start()
    with pytest.raises(KeyboardInterrupt):
        outputs.install(new, in_tmp / "out", overwrite=True)
    other_thread.set()
    assert len(calls) == 2  # the signal waited for both renames
    assert (in_tmp / "out" / "what.txt").read_text() == "new"
    assert sorted(p.name for p in in_tmp.iterdir()) in (["out"], ["out", "out.old"])  # the old one goes after


@pytest.mark.parametrize("args, message", [
    (["conformance", "write", "mine", "--overwrite"], "holds files sphref did not write as a conformance suite"),
    (["verify", "--out", "mine", "--overwrite"], "holds files sphref did not write as a verification report"),
    (["verify", "--out", "mine"], "'mine' already holds files: pass --overwrite"),
    (["sweep", "plastic-projectile", "--param", "materials.projectile.yield_stress", "--values", "1e6",
      "--out", "mine", *TINY[:6]], "holds files sphref did not write as a sweep"),
])
def test_other_commands_keep_a_directory_sphref_did_not_write(in_tmp, capsys, args, message):
    _user_directory(in_tmp / "mine")
    before = file_tree(in_tmp)
    assert cli.main(args) == 2
    assert message in one_error_line(capsys)
    assert file_tree(in_tmp) == before


def test_an_export_replaces_only_an_export(old_run, capsys):
    pytest.importorskip("meshio", reason="the export needs meshio: pip install '.[vtk]'")
    _user_directory(old_run.parent / "mine")
    assert cli.main(["export", str(old_run), "--format", "vtu", "--out", str(old_run.parent / "mine"),
                     "--overwrite"]) == 2
    assert "holds files sphref did not write as a VTK export" in one_error_line(capsys)
    assert (old_run.parent / "mine" / "thesis.tex").is_file()


@pytest.mark.parametrize("target", ["a-file", "a-directory"])
def test_verify_refuses_an_existing_file_or_report_before_running_a_check(in_tmp, capsys, monkeypatch, target):
    def checks_that_must_not_run(checkout, mode, out_dir):
        raise AssertionError("a check ran")

    monkeypatch.setattr(cli, "run_verification", checks_that_must_not_run)
    if target == "a-file":
        (in_tmp / "report").write_text("a file")
    else:
        (in_tmp / "report").mkdir()
        outputs.write_marker(in_tmp / "report", "verification-report")
    assert cli.main(["verify", "--out", "report"]) == 2
    assert ("'report' is a file, not a directory" if target == "a-file"
            else "'report' already holds files: pass --overwrite") in one_error_line(capsys)


def test_verify_replaces_its_own_report_with_overwrite(in_tmp, monkeypatch):
    def one_check(checkout, mode, out_dir):
        (out_dir / "report.md").write_text(f"report {len(list(in_tmp.iterdir()))}")
        (out_dir / "results.json").write_text('{"passed": 1, "failed": 0}')
        return 0

    monkeypatch.setattr(cli, "run_verification", one_check)
    assert cli.main(["verify", "--out", "report"]) == 0
    first = (in_tmp / "report" / "report.md").read_text()
    assert cli.main(["verify", "--out", "report", "--overwrite"]) == 0
    assert (in_tmp / "report" / "report.md").read_text() != first
    assert sorted(p.name for p in in_tmp.iterdir()) == ["report"]


def test_a_sweep_case_exports_into_its_own_directory_but_no_run_goes_into_the_sweep(in_tmp, capsys):
    pytest.importorskip("meshio", reason="the export needs meshio: pip install '.[vtk]'")
    from concurrent.futures import ThreadPoolExecutor

    from sphref.run import sweep

    overrides = [TINY[k] for k in range(1, len(TINY) - 1, 2)]
    sweep.run_sweep("plastic-projectile", "materials.projectile.yield_stress", ["1e6"], in_tmp / "sweep",
                    overrides=overrides, executor=ThreadPoolExecutor(1))
    case = in_tmp / "sweep" / "cases" / "1e6"
    assert cli.main(["export", str(case), "--format", "vtu"]) == 0  # RUN_DIR/vtk: directly in its run
    capsys.readouterr()
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", str(in_tmp / "sweep" / "cases" / "mine")]) == 2
    assert f"lies inside a sweep sphref wrote ('{in_tmp / 'sweep'}')" in one_error_line(capsys)
