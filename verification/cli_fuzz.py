"""6. Bad input never crashes ``sphref run``.

A fuzzer writes random, mostly malformed scene files — the built-in ``plastic-projectile`` scene with
one to three keys changed to values of any type (non-finite, huge, tiny, negative, strings, lists,
tables), removed, or added under random names, and one file in ten of random bytes — and runs the
command line on each, in-process. Whatever the input, ``sphref run`` must exit 0, 2 or 3; on 2 print
exactly one ``sphref: error:`` line; on 3 end with one ``sphref: run stopped:`` line after any
``sphref: warning:`` lines; and never print a traceback.

Every run is bounded by ``--set simulation.end_time=2e-5 --set simulation.max_particles=3000``, so
that a valid scene finishes in a fraction of a second; those two keys are the only ones not fuzzed.
Quick mode tries 25 scenes, full mode 1000 (hypothesis, derandomized: the same scenes every time).
"""

import contextlib
import copy
import io
import tempfile
import tomllib
from pathlib import Path

import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphref import cli
from sphref.scene import builtin_scene_text
from verification.record import CheckResult, Stopwatch

CHECK = "6. Bad input never crashes the CLI"
EXAMPLES = {"quick": 25, "full": 1000}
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
    """The bytes of a scene file: the base scene with a few keys changed, removed or added."""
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


def run_cli(scene_bytes, directory):
    """Run ``sphref run`` on the scene in ``directory``; returns (exit status, stderr lines)."""
    path = Path(directory) / "scene.toml"
    path.write_bytes(scene_bytes)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = cli.main(["run", str(path), *BOUNDS, "--out", str(Path(directory) / "out"), "--quiet",
                           "--overwrite"])
    return status, err.getvalue().strip().splitlines()


def broken_rule(status, lines):
    """What the CLI did wrong with its exit status and stderr, or None."""
    if status not in (0, 2, 3):
        return f"exit status {status}"
    if any("Traceback" in line for line in lines):
        return "a traceback"
    if status == 2 and not (len(lines) == 1 and lines[0].startswith("sphref: error: ")):
        return f"exit 2 with {len(lines)} lines on stderr"
    if status == 3 and not (lines and lines[-1].startswith("sphref: run stopped: ")
                            and all(line.startswith("sphref: warning: ") for line in lines[:-1])):
        return "exit 3 without one closing 'run stopped' line"
    return None


def run(mode, out_dir):
    counts = {0: 0, 2: 0, 3: 0}
    failures = []
    watch = Stopwatch()

    @settings(max_examples=EXAMPLES[mode], deadline=None, database=None, derandomize=True,
              suppress_health_check=list(HealthCheck))
    @given(scenes())
    def fuzz(scene_bytes):
        with tempfile.TemporaryDirectory() as directory, contextlib.chdir(directory):
            try:
                status, lines = run_cli(scene_bytes, directory)
                problem = broken_rule(status, lines)
            except Exception as error:  # the CLI raised: that is the failure this check looks for
                status, problem = None, f"{type(error).__name__}: {error}"
        counts[status] = counts.get(status, 0) + 1
        if problem:
            failures.append(f"{problem} for {scene_bytes[:300]!r}")

    with watch:
        fuzz()
    tried = sum(counts.values())
    details = (f"{tried} scenes tried: {counts[0]} ran (exit 0), {counts[2]} refused (exit 2), {counts[3]} "
               "stopped (exit 3).")
    if failures:
        details += "\n\nFirst failures:\n\n```\n" + "\n".join(failures[:5])[:4000] + "\n```"
    return [CheckResult(CHECK, "cli.fuzz", f"scenes out of {tried} on which sphref run broke a rule", len(failures),
                        0.0, 0.0, "at most", "none may: a user's bad input gets one line, never a crash",
                        seconds=watch.seconds, order_note="no resolution (a property of the command line)",
                        details=details)]
