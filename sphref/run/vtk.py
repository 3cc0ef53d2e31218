"""ParaView output: a run's snapshots as VTK files that ParaView opens as one time series.

Each snapshot becomes a ``.vtu`` point cloud (one VTK_VERTEX cell per particle; in 2-D the points get
z = 0) carrying, per particle:

- ``velocity`` (3 components; z = 0 in 2-D), ``density``, ``pressure`` (Cleary 2009, Eq. (10));
- ``deviatoric_stress`` S (9 components, row by row, which ParaView shows as a tensor) and
  ``von_mises_stress`` (Eq. (12));
- ``plastic_strain`` eps_p and ``yield_stress`` (NaN where the particle never yields: sphref stores
  infinity there, which would swamp ParaView's colour ranges);
- ``body`` (its number, in the order of the bodies in scene.toml) and ``fixed`` (1 for particles held
  at zero velocity);
- ``viscous_dissipation`` (J), the artificial viscosity's work on the pairs inside the particle's body
  so far, half of each pair's to each member (:class:`sphref.run.measures.Measures`; absent from the
  snapshots of a run made before sphref booked it).

``snapshots.pvd`` lists the ``.vtu`` files with their times. The ``.vtu`` files are written by meshio,
an optional dependency (``pip install meshio``, or the extra ``vtk``) that also reads back what it writes. meshio
writes no ``.pvd``: that is one XML element per time step, written here with xml.etree.
"""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from sphref.files import io, outputs
from sphref.physics.equations import pressure
from sphref.physics.plasticity import von_mises_stress
from sphref.scenes.scene_file import load_scene

COLLECTION_NAME = "snapshots.pvd"
MESHIO_MISSING = "VTK export needs meshio: pip install meshio"


class ExportError(Exception):
    """The export cannot be made: meshio is missing, the input is not a run, or the output is taken."""


def require_meshio():
    """The meshio module, or :class:`ExportError` saying how to install it."""
    try:
        import meshio
    except ImportError:
        raise ExportError(MESHIO_MISSING) from None
    return meshio


def _padded_to_3d(vectors):
    return np.pad(vectors, ((0, 0), (0, 3 - vectors.shape[1])))


def point_fields(snapshot, rho0, c0):
    """Every per-particle array of a .vtu file, by name, from a snapshot (a dict as returned by
    :func:`sphref.files.io.read_snapshot`) and the particles' reference density and bulk sound speed."""
    n = len(snapshot["rho"])
    return {
        "velocity": _padded_to_3d(snapshot["v"]),
        "density": snapshot["rho"],
        "pressure": pressure(snapshot["rho"], rho0, c0),
        "deviatoric_stress": snapshot["S"].reshape(n, 9),
        "von_mises_stress": von_mises_stress(snapshot["S"]),
        "plastic_strain": snapshot["eps_p"],
        "yield_stress": np.where(np.isfinite(snapshot["sigma_y"]), snapshot["sigma_y"], np.nan),
        "body": snapshot["body"].astype(np.int32),
        "fixed": snapshot["fixed"].astype(np.uint8),  # VTK has no boolean arrays
    } | ({"viscous_dissipation": snapshot["viscous_dissipation"]} if "viscous_dissipation" in snapshot else {})


def write_collection(path, entries):
    """Write a .pvd collection of ``(time, file name)`` entries atomically, in the order given."""
    root = ET.Element("VTKFile", type="Collection", version="0.1")
    collection = ET.SubElement(root, "Collection")
    for time, name in entries:
        ET.SubElement(collection, "DataSet", timestep=repr(float(time)), group="", part="0", file=name)
    ET.indent(root)
    io.write_atomic(path, ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n")


def _reference_state(scene, snapshot, path):
    """rho0 and c0 of every particle, from the materials of its body in ``scene``."""
    names = [str(name) for name in snapshot["body_names"]]
    if names != list(scene.bodies):
        raise ExportError(f"'{path}' holds bodies {names}, but its scene.toml has {list(scene.bodies)}")
    materials = [scene.materials[scene.bodies[name].material] for name in names]
    rho0 = np.array([material.density for material in materials])[snapshot["body"]]
    c0 = np.array([material.sound_speed for material in materials])[snapshot["body"]]
    return rho0, c0


def _read(path):
    try:
        return io.read_snapshot(path)
    except ValueError as error:  # a damaged snapshot
        raise ExportError(str(error)) from None


def _check_output(run_dir, out_dir):
    """Refuse an output that would replace the run itself or lie among its snapshots."""
    run, out = run_dir.resolve(), out_dir.resolve()
    snapshots = run / "snapshots"
    if out == run or out in run.parents or out == snapshots or snapshots in out.parents:
        raise ExportError(f"--out '{out_dir}' would replace the run or its snapshots: choose another directory")


def export_run(run_dir, out_dir=None, overwrite=False):
    """Write every snapshot of the run in ``run_dir`` as .vtu files and a .pvd collection in ``out_dir``
    (default ``run_dir/vtk``); returns the path of the .pvd and the number of snapshots.

    The export is written to ``OUT.partial`` beside ``out_dir`` and put in its place by renames, so
    ``out_dir`` always holds one whole export (and replaces only an export sphref wrote,
    :mod:`sphref.files.outputs`); a snapshot found damaged on the way leaves nothing behind.
    """
    meshio = require_meshio()
    run_dir = Path(run_dir)
    out_dir = run_dir / "vtk" if out_dir is None else Path(out_dir)
    if not (run_dir / "scene.toml").is_file():
        raise ExportError(f"'{run_dir}' is not a run directory (it has no scene.toml)")
    snapshot_paths = io.list_snapshots(run_dir / "snapshots")
    if not snapshot_paths:
        raise ExportError(f"'{run_dir}' holds no snapshots to export")
    _check_output(run_dir, out_dir)
    scene = load_scene(str(run_dir / "scene.toml"))
    rho0, c0 = _reference_state(scene, _read(snapshot_paths[0]), snapshot_paths[0])  # bodies never change

    scratch = outputs.prepare(out_dir, "vtk-export", overwrite, ".partial", inside="run")
    try:
        entries = []
        for path in snapshot_paths:
            snapshot = _read(path)
            mesh = meshio.Mesh(points=_padded_to_3d(snapshot["x"]),
                               cells=[("vertex", np.arange(len(snapshot["x"])).reshape(-1, 1))],
                               point_data=point_fields(snapshot, rho0, c0))
            name = path.with_suffix(".vtu").name
            meshio.write(scratch / name, mesh, file_format="vtu")
            entries.append((float(snapshot["time"]), name))
        write_collection(scratch / COLLECTION_NAME, entries)
    except BaseException:  # a full disk, Ctrl-C: no half-written export is left
        outputs.discard(scratch)
        raise
    outputs.install(scratch, out_dir, overwrite)
    return out_dir / COLLECTION_NAME, len(entries)
