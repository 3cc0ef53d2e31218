"""ParaView output (sphref/run/vtk.py): `sphref run --vtk` and `sphref export`.

The files are read back with meshio and compared with the snapshots they came from, array by array.
One run (the 20 mm lattice, 184 particles, into contact at 0.73 ms and on to 2 ms, so that the
stresses and plastic strains are not zero) serves every test that only reads.
"""

import json
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from sphref import cli
from sphref.files import io, outputs
from sphref.run.vtk import COLLECTION_NAME, MESHIO_MISSING

SHORT_CONTACT = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=0.002",
                 "--set", "simulation.snapshot_interval=5e-4"]
TINY = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=0.0005"]
K = 1.22e10  # Table 1: the bulk modulus of both bodies of plastic-projectile
RHO0 = 7850.0


def meshio_or_skip():
    return pytest.importorskip("meshio", reason="the VTK export needs meshio: pip install meshio")


def one_error_line(capsys):
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("sphref: error: "), captured.err
    return lines[0]


def tree_state(directory):
    """Every file under ``directory`` with its bytes, to tell that nothing changed."""
    return {path.relative_to(directory): path.read_bytes() for path in sorted(directory.rglob("*")) if path.is_file()}


def collection_entries(path):
    """(time, file) of every data set listed in a .pvd, in the file's order."""
    return [(float(d.get("timestep")), d.get("file")) for d in ET.parse(path).getroot().iter("DataSet")]


@pytest.fixture(scope="module")
def run_with_vtk(tmp_path_factory):
    meshio_or_skip()
    out = tmp_path_factory.mktemp("vtk") / "run"
    assert cli.main(["run", "plastic-projectile", *SHORT_CONTACT, "--out", str(out), "--quiet", "--vtk"]) == 0
    return out


@pytest.fixture
def tiny_run(copy_of_a_run, in_tmp):
    return copy_of_a_run(in_tmp / "run", *TINY, "--quiet")


def test_run_with_vtk_writes_one_vtu_per_snapshot_and_a_collection(run_with_vtk):
    snapshots = io.list_snapshots(run_with_vtk / "snapshots")
    assert len(snapshots) == 5
    written = sorted(path.name for path in (run_with_vtk / "vtk").iterdir())
    assert written == sorted([outputs.MARKER, COLLECTION_NAME] + [path.with_suffix(".vtu").name for path in snapshots])


def test_the_collection_lists_every_snapshot_with_its_time_in_order(run_with_vtk):
    snapshots = [io.read_snapshot(path) for path in io.list_snapshots(run_with_vtk / "snapshots")]
    entries = collection_entries(run_with_vtk / "vtk" / COLLECTION_NAME)
    assert [name for _, name in entries] == [f"snapshot_{k:05d}.vtu" for k in range(len(snapshots))]
    assert [time for time, _ in entries] == [float(s["time"]) for s in snapshots]  # exactly: written with repr
    assert np.all(np.diff([time for time, _ in entries]) > 0)


def test_each_vtu_holds_its_snapshot(run_with_vtk):
    meshio = meshio_or_skip()
    for path in io.list_snapshots(run_with_vtk / "snapshots"):
        snapshot = io.read_snapshot(path)
        mesh = meshio.read(run_with_vtk / "vtk" / path.with_suffix(".vtu").name)
        n = len(snapshot["x"])
        np.testing.assert_array_equal(mesh.points[:, :2], snapshot["x"])
        np.testing.assert_array_equal(mesh.points[:, 2], 0.0)
        assert [block.type for block in mesh.cells] == ["vertex"]
        np.testing.assert_array_equal(mesh.cells[0].data.ravel(), np.arange(n))
        data = mesh.point_data
        np.testing.assert_array_equal(data["velocity"][:, :2], snapshot["v"])
        np.testing.assert_array_equal(data["velocity"][:, 2], 0.0)
        np.testing.assert_array_equal(data["density"], snapshot["rho"])
        np.testing.assert_array_equal(data["deviatoric_stress"].reshape(n, 3, 3), snapshot["S"])
        np.testing.assert_array_equal(data["plastic_strain"], snapshot["eps_p"])
        np.testing.assert_array_equal(data["body"], snapshot["body"])
        np.testing.assert_array_equal(data["fixed"], snapshot["fixed"])
        np.testing.assert_array_equal(data["viscous_dissipation"], snapshot["viscous_dissipation"])
        # Eq. (10) with c0^2 = K / rho0; sigma_vm = sqrt(3/2 S:S)
        np.testing.assert_allclose(data["pressure"], K * (snapshot["rho"] / RHO0 - 1.0), rtol=1e-12, atol=1e-3)
        np.testing.assert_allclose(data["von_mises_stress"], np.sqrt(1.5 * (snapshot["S"] ** 2).sum(axis=(1, 2))),
                                   rtol=1e-12)
        elastic = np.isinf(snapshot["sigma_y"])
        assert np.isnan(data["yield_stress"][elastic]).all()
        np.testing.assert_array_equal(data["yield_stress"][~elastic], snapshot["sigma_y"][~elastic])
    # the comparisons above mean something: by the last snapshot the bodies are stressed and yielding
    assert np.abs(snapshot["S"]).max() > 1e6 and snapshot["eps_p"].max() > 0 and snapshot["fixed"].any()
    assert snapshot["viscous_dissipation"].max() > 0


def test_export_writes_the_same_files_as_run_vtk(run_with_vtk, tmp_path, capsys):
    meshio = meshio_or_skip()
    out = tmp_path / "again"
    assert cli.main(["export", str(run_with_vtk), "--format", "vtu", "--out", str(out)]) == 0
    assert f"wrote {out}/: 5 .vtu files and {COLLECTION_NAME}" in capsys.readouterr().out
    assert collection_entries(out / COLLECTION_NAME) == collection_entries(run_with_vtk / "vtk" / COLLECTION_NAME)
    for _, name in collection_entries(out / COLLECTION_NAME):
        first, second = meshio.read(out / name), meshio.read(run_with_vtk / "vtk" / name)
        np.testing.assert_array_equal(first.points, second.points)
        assert first.point_data.keys() == second.point_data.keys()
        for key in first.point_data:
            np.testing.assert_array_equal(first.point_data[key], second.point_data[key])


def test_export_defaults_to_the_run_directory_and_keeps_an_export_without_overwrite(tiny_run, capsys):
    meshio_or_skip()
    assert cli.main(["export", str(tiny_run), "--format", "vtu"]) == 0
    assert (tiny_run / "vtk" / COLLECTION_NAME).is_file()
    capsys.readouterr()
    before = tree_state(tiny_run)
    assert cli.main(["export", str(tiny_run), "--format", "vtu"]) == 2
    assert "--overwrite" in one_error_line(capsys)
    assert tree_state(tiny_run) == before
    assert cli.main(["export", str(tiny_run), "--format", "vtu", "--overwrite"]) == 0
    assert tree_state(tiny_run).keys() == before.keys()


@pytest.mark.parametrize("out", [".", "snapshots"])
def test_export_never_replaces_the_run_itself(out, tiny_run, capsys):
    meshio_or_skip()
    before = tree_state(tiny_run)
    assert cli.main(["export", str(tiny_run), "--format", "vtu", "--out", str(tiny_run / out), "--overwrite"]) == 2
    assert "would replace the run" in one_error_line(capsys)
    assert tree_state(tiny_run) == before


def test_export_refuses_a_directory_that_holds_no_run(in_tmp, capsys):
    meshio_or_skip()
    (in_tmp / "notes.txt").write_text("not a run")
    assert cli.main(["export", str(in_tmp), "--format", "vtu"]) == 2
    assert "is not a run directory" in one_error_line(capsys)
    assert [path.name for path in in_tmp.iterdir()] == ["notes.txt"]


def test_export_refuses_a_run_without_snapshots(tiny_run, capsys):
    meshio_or_skip()
    for path in io.list_snapshots(tiny_run / "snapshots"):
        path.unlink()
    before = tree_state(tiny_run)
    assert cli.main(["export", str(tiny_run), "--format", "vtu"]) == 2
    assert "holds no snapshots" in one_error_line(capsys)
    assert tree_state(tiny_run) == before and not (tiny_run / "vtk").exists()


def test_an_unknown_format_is_a_usage_error(tiny_run, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["export", str(tiny_run), "--format", "vtk-legacy"])
    assert exit_.value.code == 2
    assert "invalid choice: 'vtk-legacy'" in one_error_line(capsys)
    assert not (tiny_run / "vtk").exists()


def test_without_meshio_the_error_is_one_line_and_nothing_is_written(tiny_run, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "meshio", None)  # `import meshio` now raises ImportError
    assert cli.main(["export", str(tiny_run), "--format", "vtu"]) == 2
    assert one_error_line(capsys) == f"sphref: error: {MESHIO_MISSING}"
    assert MESHIO_MISSING == "VTK export needs meshio: pip install meshio"
    assert not (tiny_run / "vtk").exists()

    out = tiny_run.parent / "never"
    assert cli.main(["run", "plastic-projectile", *TINY, "--out", str(out), "--quiet", "--vtk"]) == 2
    assert one_error_line(capsys) == f"sphref: error: {MESHIO_MISSING}"
    assert not out.exists() and not out.with_name("never.running").exists()  # refused before the run


def test_a_resumed_run_rewrites_its_export_to_its_end(in_tmp, capsys):
    meshio_or_skip()
    scene = ["--set", "simulation.resolution=0.02", "--set", "simulation.end_time=0.002",
             "--set", "simulation.snapshot_interval=1e-4", "--quiet"]
    checkout = str(Path(cli.__file__).resolve().parents[1])
    process = subprocess.Popen([sys.executable, "-m", "sphref.cli", "run", "plastic-projectile", *scene, "--vtk",
                                "--out", "cut"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": checkout})
    deadline = time.monotonic() + 120
    while len(io.list_snapshots(in_tmp / "cut.running" / "snapshots")) < 5:
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    process.communicate(timeout=120)
    assert process.returncode == 130
    assert json.loads((in_tmp / "cut" / "summary.json").read_text())["status"] == "interrupted"
    interrupted = collection_entries(in_tmp / "cut" / "vtk" / COLLECTION_NAME)
    assert len(interrupted) == len(io.list_snapshots(in_tmp / "cut" / "snapshots")) < 21

    assert cli.main(["run", "--resume", "cut", "--quiet"]) == 0  # no --vtk: the run's export is kept up to date
    resumed = collection_entries(in_tmp / "cut" / "vtk" / COLLECTION_NAME)
    assert len(resumed) == len(io.list_snapshots(in_tmp / "cut" / "snapshots")) == 21
    assert resumed[: len(interrupted)] == interrupted
    assert resumed[-1][0] == pytest.approx(0.002)
