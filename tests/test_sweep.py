"""sphref.sweep: one case per value, any Executor, atomic cases, resume without recomputation."""

import json
from concurrent.futures import ThreadPoolExecutor

import pytest

from sphref import sweep
from sphref.cli import main
from sphref.scene import SceneError

TINY = ["simulation.resolution=0.02", "simulation.end_time=0.0003", "simulation.snapshot_interval=0.0003"]
PARAM = "materials.projectile.yield_stress"


class CountingExecutor(ThreadPoolExecutor):
    """An Executor that counts the cases submitted to it."""

    def __init__(self):
        super().__init__(max_workers=1)
        self.submitted = []

    def submit(self, fn, *args, **kwargs):
        self.submitted.append(args[1])
        return super().submit(fn, *args, **kwargs)


def test_sweep_runs_one_case_per_value_and_resumes_without_recomputing(tmp_path):
    first = CountingExecutor()
    rows = sweep.run_sweep("plastic-projectile", PARAM, ["1e5", "1e7"], tmp_path, overrides=TINY, executor=first)
    assert first.submitted == [[f"{PARAM}=1e5"], [f"{PARAM}=1e7"]]
    assert [row["value"] for row in rows] == [1e5, 1e7]
    finished = (tmp_path / "cases" / "1e5" / "summary.json").read_text()

    # An interrupted case leaves only its scratch directory; the resumed sweep reruns just that one.
    (tmp_path / "cases" / "1e6.running").mkdir()
    second = CountingExecutor()
    rows = sweep.run_sweep("plastic-projectile", PARAM, ["1e5", "1e6", "1e7"], tmp_path, overrides=TINY,
                           executor=second)
    assert second.submitted == [[f"{PARAM}=1e6"]]
    assert not (tmp_path / "cases" / "1e6.running").exists()
    assert (tmp_path / "cases" / "1e5" / "summary.json").read_text() == finished
    assert [row["value"] for row in rows] == [1e5, 1e6, 1e7]
    csv_rows = sweep.read_sweep(tmp_path / "sweep.csv")
    assert [float(r["value"]) for r in csv_rows] == [1e5, 1e6, 1e7]
    assert {"coefficient_of_restitution", "max_plastic_strain_projectile", "separated", "wall_time_s"} <= set(csv_rows[0])


def test_each_case_records_its_own_parameter_value(tmp_path):
    sweep.run_sweep("plastic-projectile", PARAM, ["2e6"], tmp_path, overrides=TINY, executor=ThreadPoolExecutor(1))
    scene_text = (tmp_path / "cases" / "2e6" / "scene.toml").read_text()
    assert "yield_stress = 2000000.0" in scene_text
    assert json.loads((tmp_path / "cases" / "2e6" / "summary.json").read_text())["status"] == "completed"


def test_a_bad_value_is_refused_before_any_case_runs(tmp_path):
    with pytest.raises(SceneError, match="yield_stress"):
        sweep.run_sweep("plastic-projectile", PARAM, ["1e6", "-5"], tmp_path, overrides=TINY,
                        executor=CountingExecutor())
    assert not any((tmp_path / "cases").iterdir())


def test_sweep_command_writes_table_and_figures(tmp_path, capsys):
    status = main(["sweep", "plastic-projectile", "--param", PARAM, "--values", "1e5,1e7", "--workers", "2",
                   "--out", str(tmp_path)] + [item for pair in (("--set", s) for s in TINY) for item in pair])
    assert status == 0
    assert (tmp_path / "sweep.csv").exists()
    assert (tmp_path / "restitution.png").stat().st_size > 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].split()[:2] == ["value", "COR"]
    assert [line.split()[0] for line in table[1:3]] == ["100000", "1e+07"]
