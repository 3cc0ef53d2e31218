"""SIGINT or SIGTERM at a random moment of each phase of ``sphref run`` leaves the old run or the new
complete run in OUT, never neither, with one line on stderr and exit status 130 or 143: while the
modules load, while it steps (tests/test_run_safety.py), while the run is installed
(tests/test_nothing_lost.py) and while the figures are drawn."""

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sphref import cli
from sphref.files import io
from helpers import file_tree

TINY = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=2e-4", "--quiet"]
CHECKOUT = str(Path(cli.__file__).resolve().parents[1])
SIGNALS = [(signal.SIGINT, 130), (signal.SIGTERM, 143)]


def _default_sigint():
    """In the child: Ctrl-C as in a terminal, even when these tests run where SIGINT is ignored (a shell
    ignores it in the commands it starts in the background)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _sphref(*args, cwd, python_options=()):
    """``python -m sphref`` (the console command's own entry point) in a child process."""
    return subprocess.Popen([sys.executable, *python_options, "-m", "sphref", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": CHECKOUT},
                            preexec_fn=_default_sigint)


@pytest.mark.parametrize("signal_number, exit_status", SIGNALS)
def test_a_signal_while_loading_ends_quietly_and_keeps_the_old_run(in_tmp, copy_of_a_run, signal_number, exit_status):
    copy_of_a_run(in_tmp / "run", *TINY)
    before = file_tree(in_tmp)
    # -X importtime writes a line to stderr as each module is loaded: the signal goes at a random one
    # of those that sphref.cli loads, once sphref.run.stopping (its handler) is in place
    process = _sphref("run", "plastic-projectile", *TINY, "--out", "run", "--overwrite", cwd=in_tmp,
                      python_options=["-X", "importtime"])
    while "sphref.run.stopping" not in process.stderr.readline():
        assert process.poll() is None
    for _ in range(random.randint(1, 300)):  # sphref.cli loads some seven hundred more
        process.stderr.readline()
    process.send_signal(signal_number)
    _, err = process.communicate(timeout=120)
    assert process.returncode == exit_status, err
    said = [line for line in err.splitlines() if not line.startswith("import time:")]
    assert said == [f"sphref: interrupted by {signal_number.name} while starting; nothing was written"]
    assert file_tree(in_tmp) == before


def _wait_for(predicate, process, timeout=120):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.002)


@pytest.mark.parametrize("signal_number, exit_status", SIGNALS)
def test_a_signal_while_the_figures_are_drawn_leaves_the_new_run_installed(in_tmp, signal_number, exit_status):
    # many snapshots, so that frames.png takes a while to draw
    process = _sphref("run", "plastic-projectile", *TINY, "--set", "simulation.snapshot_interval=1e-5",
                      "--out", "run", cwd=in_tmp)
    _wait_for(lambda: (in_tmp / "run" / "summary.json").is_file(), process)  # installed: the figures come next
    time.sleep(random.uniform(0.0, 0.3))
    process.send_signal(signal_number)
    _, err = process.communicate(timeout=120)
    if process.returncode == 0:
        pytest.skip("the figures were drawn before the signal came")  # a very fast machine; the run is whole
    assert process.returncode == exit_status, err
    assert err == (f"sphref: interrupted by {signal_number.name} while drawing the figures: the run in run/ is "
                   "complete; draw them with `sphref figures run`\n")
    summary = json.loads((in_tmp / "run" / "summary.json").read_text())
    assert summary["status"] == "completed" and len(io.list_snapshots(in_tmp / "run" / "snapshots")) == 21
    assert sorted(p.name for p in in_tmp.iterdir()) == ["run"]
    assert not list((in_tmp / "run").glob("*.tmp*"))  # a figure half-written was removed
    assert cli.main(["figures", "run"]) == 0
    assert (in_tmp / "run" / "frames.png").is_file() and (in_tmp / "run" / "plastic_strain.png").is_file()


def test_figures_refuses_a_directory_that_holds_no_run(in_tmp, capsys):
    (in_tmp / "mine").mkdir()
    assert cli.main(["figures", "mine"]) == 2
    assert capsys.readouterr().err == ("sphref: error: 'mine' holds no run that this sphref wrote "
                                       "(no .sphref-output file)\n")
