"""A fuzzer for ``sphref run``: random, mostly malformed scenes (wrong types, non-finite, huge, tiny,
missing and extra keys, random bytes). Whatever the input, the CLI exits 0, 2 or 3, says why in one
line (2) or ends with one "run stopped" line (3), and never shows a traceback.

Every run is bounded by ``--set simulation.end_time=2e-5 --set simulation.max_particles=3000`` so that
a valid scene finishes in a fraction of a second; those two keys are the only ones not fuzzed.
The default suite tries 25 scenes; a longer campaign: ``SPHREF_FUZZ_EXAMPLES=1000 python -m pytest
tests/test_fuzz_cli.py``.
"""

import copy
import os
import tomllib

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphref import cli
from sphref.scene import builtin_scene_text

BASE = tomllib.loads(builtin_scene_text("plastic-projectile"))
BASE["simulation"]["resolution"] = 0.02
BOUNDS = ["--set", "simulation.end_time=2e-5", "--set", "simulation.max_particles=3000"]

scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e-12, 2.5, 0.02]),
    st.integers(-10**6, 10**6),
    st.booleans(),
    st.text(max_size=8),
)
values = st.one_of(scalars, st.lists(scalars, max_size=4), st.dictionaries(st.text(max_size=5), scalars, max_size=2))


def _paths(table, prefix=()):
    for key, value in table.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _paths(value, (*prefix, key))


PATHS = list(_paths(BASE))


@st.composite
def scenes(draw):
    """The TOML bytes of a scene: the base scene with a few keys changed, removed or added."""
    if draw(st.integers(0, 9)) == 0:
        return draw(st.binary(max_size=64))
    scene = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        table = scene
        for key in path[:-1]:
            table = table.get(key) if isinstance(table.get(key), dict) else None
            if table is None:
                break
        if table is None:
            continue
        action = draw(st.sampled_from(["change", "remove", "add"]))
        if action == "change":
            table[path[-1]] = draw(values)
        elif action == "remove":
            table.pop(path[-1], None)
        else:
            table[draw(st.text(min_size=1, max_size=8))] = draw(values)
    return tomli_w.dumps(scene).encode()


@settings(max_examples=int(os.environ.get("SPHREF_FUZZ_EXAMPLES", 25)), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(scenes())
def test_any_scene_gives_exit_0_2_or_3_and_never_a_traceback(in_tmp, capsys, scene_bytes):
    path = in_tmp / "scene.toml"
    path.write_bytes(scene_bytes)
    out = in_tmp / "out"
    status = cli.main(["run", str(path), *BOUNDS, "--out", str(out), "--quiet", "--overwrite"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status in (0, 2, 3)
    assert not any("Traceback" in line for line in err)
    if status == 2:
        assert len(err) == 1 and err[0].startswith("sphref: error: "), err
    elif status == 3:
        assert err[-1].startswith("sphref: run stopped: ") and all(
            line.startswith("sphref: warning: ") for line in err[:-1]), err


@pytest.mark.parametrize("scene_bytes", [b"", b"\xff\xfe\x00", b"[bodies]\n", b"[simulation]\nresolution = 'fine'\n"])
def test_known_bad_files_are_one_line(in_tmp, capsys, scene_bytes):
    (in_tmp / "scene.toml").write_bytes(scene_bytes)
    assert cli.main(["run", "scene.toml", *BOUNDS, "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sphref: error: "), err
