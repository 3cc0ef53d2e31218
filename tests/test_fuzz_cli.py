"""The fuzzer of ``sphref run`` (verification/cli_fuzz.py, which states the rules) under pytest, with
hypothesis free to explore new scenes on every run and to shrink a failure to a small example.

The default suite tries 25 scenes; a longer campaign: ``SPHREF_FUZZ_EXAMPLES=1000 python -m pytest
tests/test_fuzz_cli.py`` (the verification suite's full mode tries 1000 fixed ones).
"""

import os

import pytest
from hypothesis import HealthCheck, given, settings

from sphref import cli
from verification.cli_fuzz import BOUNDS, broken_rule, run_cli, scenes


@settings(max_examples=int(os.environ.get("SPHREF_FUZZ_EXAMPLES", 25)), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(scenes())
def test_any_scene_gives_exit_0_2_or_3_and_never_a_traceback(in_tmp, scene_bytes):
    status, lines = run_cli(scene_bytes, in_tmp)
    assert broken_rule(status, lines) is None, lines


@pytest.mark.parametrize("scene_bytes", [b"", b"\xff\xfe\x00", b"[bodies]\n", b"[simulation]\nresolution = 'fine'\n"])
def test_known_bad_files_are_one_line(in_tmp, capsys, scene_bytes):
    (in_tmp / "scene.toml").write_bytes(scene_bytes)
    assert cli.main(["run", "scene.toml", *BOUNDS, "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sphref: error: "), err


@pytest.mark.parametrize("status, lines, problem", [
    (1, [], "exit status 1"),
    (0, ["Traceback (most recent call last):"], "a traceback"),
    (2, ["sphref: error: unknown key '", "' (known: ...)"], "exit 2 with 2 lines on stderr"),
    (3, ["sphref: warning: energy", "sphref: error: x"], "exit 3 without one closing 'run stopped' line"),
    (3, ["sphref: warning: energy", "sphref: run stopped: NaN"], None),
])
def test_the_fuzzer_names_each_broken_rule(status, lines, problem):
    assert broken_rule(status, lines) == problem
