"""Figures of a run: bodies shaded by plastic strain (like Cleary 2009 Figs. 2-3), or by von Mises stress
where nothing can yield, and strain histories (Fig. 5)."""

import re
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from scipy.spatial import Voronoi, cKDTree  # noqa: E402

from sphref.files import io  # noqa: E402
from sphref.physics.plasticity import von_mises_stress  # noqa: E402

STRAIN_COLOURMAP = "viridis"
PLASTIC_STRAIN = "plastic strain $\\varepsilon^p$"
VON_MISES = "von Mises stress (MPa)"


def _counter_clockwise(vertices, centre):
    """The vertices of a convex polygon that contains ``centre``, ordered anticlockwise about it."""
    return vertices[np.argsort(np.arctan2(vertices[:, 1] - centre[1], vertices[:, 0] - centre[0]))]


def _cut(polygon, centre, direction, reach):
    """The part of a convex polygon that lies within ``reach`` of ``centre`` along the unit vector
    ``direction`` (one step of Sutherland and Hodgman's clipping)."""
    beyond = (polygon - centre) @ direction - reach  # > 0: on the far side of the cut
    following, beyond_following = np.roll(polygon, -1, axis=0), np.roll(beyond, -1)
    crossing = (beyond > 0) != (beyond_following > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = np.where(crossing, beyond / (beyond - beyond_following), 0.0)
    candidates = np.stack([polygon, polygon + fraction[:, None] * (following - polygon)], axis=1)
    return candidates[np.column_stack([beyond <= 0, crossing])]


DISC_DIRECTIONS = np.column_stack([np.cos(np.arange(24) * np.pi / 12), np.sin(np.arange(24) * np.pi / 12)])


def particle_cells(x, body, dx):
    """The polygon each particle of a 2-D snapshot is drawn as: its Voronoi cell among the particles of
    its body, cut where the body ends, so that a body is drawn as solid material however it deforms.

    A flattened body's particles are not on a square lattice: the material is nearly incompressible
    (the density stays within a few per cent of rho0), so where rows are squeezed together along one
    axis they are pulled apart along the other at the same volume per particle. Squares of one size,
    even of each particle's current volume, then overlap along one axis and leave white streaks along
    the other that look like cracks. The Voronoi cells of a body (each the region nearer its particle
    than to any other of the body) fill it without gap or overlap.

    Where the body ends (a free surface, or a gap between two of its pieces) a cell would reach on into
    the empty space. There the mirror image of a neighbour through the particle lands in empty space
    (no other particle within their spacing, nor within dx), and the cell is cut half their spacing
    out, where the mirror image's cell would begin: on an undeformed surface that leaves exactly the
    square of side dx, and a body come apart (pieces more than 2h = 3 dx apart) shows its gap. No cell
    reaches much farther than dx from its particle, which bounds the cells of particles with few neighbours.
    """
    cells = [None] * len(x)
    for number in np.unique(body):
        members = np.flatnonzero(body == number)
        points = x[members]
        # four far corners put every particle inside the hull, so that every cell is bounded
        lo, hi = points.min(axis=0), points.max(axis=0)
        margin = float(np.max(hi - lo)) + 10 * dx
        corners = np.array([[lo[0] - margin, lo[1] - margin], [hi[0] + margin, lo[1] - margin],
                            [hi[0] + margin, hi[1] + margin], [lo[0] - margin, hi[1] + margin]])
        voronoi = Voronoi(np.vstack([points, corners]))
        pairs = voronoi.ridge_points[(voronoi.ridge_points < len(points)).all(axis=1)]
        particle, neighbour = np.concatenate([pairs, pairs[:, ::-1]]).T  # each pair of adjacent cells, both ways
        away = points[particle] - points[neighbour]
        spacing = np.linalg.norm(away, axis=1)
        # from each neighbour's mirror image through the particle to the nearest other particle
        distance, nearest = cKDTree(points).query(points[particle] + away, k=2)
        mirror_gap = np.where(nearest[:, 0] == particle, distance[:, 1], distance[:, 0])
        ends = (mirror_gap > np.maximum(spacing, dx)) & (spacing > 0)
        order = np.argsort(particle[ends], kind="stable")
        cut_particle, cut_away, cut_spacing = particle[ends][order], away[ends][order], spacing[ends][order]
        first = np.searchsorted(cut_particle, np.arange(len(points) + 1))
        for k, (index, centre) in enumerate(zip(members, points)):
            cell = _counter_clockwise(voronoi.vertices[voronoi.regions[voronoi.point_region[k]]], centre)
            cuts = slice(first[k], first[k + 1])
            for direction, spacing_k in zip(cut_away[cuts], cut_spacing[cuts]):
                cell = _cut(cell, centre, direction / spacing_k, 0.5 * spacing_k)
            if np.max(np.linalg.norm(cell - centre, axis=1), initial=0.0) > dx:
                for direction in DISC_DIRECTIONS:
                    cell = _cut(cell, centre, direction, dx)
            cells[index] = cell
    return cells


def mid_plane_slice(x_reference, body, dx):
    """The particles a 3-D figure draws: of each body, the layer of particles nearest the mid-plane of
    the scene, z_mid = (min z + max z) / 2 of ``x_reference`` (N, 3), and within dx/2 of that layer.

    Chosen from ``x_reference`` (a run's initial positions, whose layers are exact lattice planes), so
    that every frame draws the same particles. A body whose nearest layer is more than dx from z_mid
    does not cross the mid-plane and is left out. Returns the (N,) mask and z_mid.

    A projection along z through every layer would be hard to read: a plate deflects less towards its
    edges than at its middle, so its layers would be drawn over one another as a smeared bulge, and
    the colour of each spot would be that of whichever layer is drawn last.
    """
    z = x_reference[:, 2]
    z_mid = 0.5 * (z.min() + z.max())
    mask = np.zeros(len(z), dtype=bool)
    for number in np.unique(body):
        members = body == number
        layer = z[members][np.argmin(np.abs(z[members] - z_mid))]
        if abs(layer - z_mid) <= dx * (1 + 1e-9):
            mask |= members & (np.abs(z - layer) < 0.5 * dx)
    return mask, float(z_mid)


def _slice_frames(frames, reference_x, dx):
    """2-D frames of the mid-plane slice of 3-D ``frames`` (:func:`mid_plane_slice` of ``reference_x``),
    and a line that says what is drawn; 2-D frames are returned as they are, with no line."""
    if frames[0]["x"].shape[1] == 2:
        return frames, ""
    mask, z_mid = mid_plane_slice(reference_x, frames[0]["body"], dx)
    sliced = [dict(f, x=f["x"][mask, :2], body=f["body"][mask], eps_p=f["eps_p"][mask], S=f["S"][mask],
                   sigma_y=f["sigma_y"][mask]) for f in frames]
    return sliced, (f"3-D scene, slice z = {z_mid + 0.0:.3g} m: each body's particle layer nearest this mid-plane "
                    f"({int(mask.sum())} of {len(mask)} particles drawn)")


def _particle_patches(x, body, dx, values, norm, ax):
    """Draw the particles of a 2-D snapshot (a 3-D one's :func:`mid_plane_slice`) shaded by ``values``:
    their :func:`particle_cells`."""
    shapes = particle_cells(x, body, dx)
    # without antialiasing, cells that share an edge leave no hairline seam between them
    collection = PolyCollection(shapes, cmap=STRAIN_COLOURMAP, norm=norm, linewidths=0, antialiaseds=False)
    collection.set_array(values)
    ax.add_collection(collection)
    return collection


def _draw_strain_panels(panels, dx, path, figsize, title, sharey=False, note="", stacked=False,
                        shading=PLASTIC_STRAIN):
    """One panel per (x, body, values, (xlim, ylim), label), all on one colour scale of ``shading`` (the
    colour bar's label: plastic strain unless told), side by side or, ``stacked``, one above the other
    (sharing x); ``note`` (what a 3-D figure draws) goes under the title, wrapped to the figure's width."""
    strain_max = max(float(np.max(strain, initial=0.0)) for _, _, strain, _, _ in panels)
    norm = matplotlib.colors.Normalize(vmin=0.0, vmax=strain_max if strain_max > 0 else 1.0)
    layout = (len(panels), 1) if stacked else (1, len(panels))
    fig, axes = plt.subplots(*layout, figsize=figsize, sharey=sharey and not stacked, sharex=stacked,
                             constrained_layout=True)
    axes = np.atleast_1d(axes)
    for ax, (x, body, strain, (xlim, ylim), label) in zip(axes, panels):
        collection = _particle_patches(x, body, dx, strain, norm, ax)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("" if stacked and ax is not axes[-1] else "x (m)")
        if stacked or ax is axes[0]:
            ax.set_ylabel("y (m)")
    fig.colorbar(collection, ax=axes, label=shading, shrink=0.8)
    if note:  # about 12 characters of 10-point text per inch
        title = "\n".join([*([title] if title else []), textwrap.fill(note, width=max(30, int(12 * figsize[0])))])
    if title:
        fig.suptitle(title, fontsize=10)
    io.save_figure(fig, path)
    plt.close(fig)


def plot_snapshots(snapshots, dx, path, title="", n_frames=6, focus=None):
    """Bodies at ``n_frames`` instants, shaded by cumulative plastic strain, one shared colour bar; where
    no particle can yield (every yield stress infinite), by von Mises stress instead, which in an elastic
    scene shows the stress waves where plastic strain would be one colour.

    ``snapshots`` is a list of dicts as returned by :func:`sphref.files.io.read_snapshot`. ``focus`` names a
    body whose extent over the frames sets the view (others may leave it); default: everything. In 3-D
    the frames show the mid-plane slice (:func:`mid_plane_slice`) of the first snapshot's particles.
    """
    picks = np.unique(np.linspace(0, len(snapshots) - 1, min(n_frames, len(snapshots))).round().astype(int))
    frames, slice_note = _slice_frames([snapshots[k] for k in picks], snapshots[0]["x"], dx)
    if focus is None:
        all_x = np.concatenate([f["x"] for f in frames])
    else:
        names = [str(n) for n in frames[0]["body_names"]]
        all_x = np.concatenate([f["x"][f["body"] == names.index(focus)] for f in frames])
    lo, hi = all_x.min(axis=0) - dx, all_x.max(axis=0) + dx
    limits = ((lo[0], hi[0]), (lo[1], hi[1]))
    elastic = not any(np.isfinite(f["sigma_y"]).any() for f in frames)
    shading = VON_MISES if elastic else PLASTIC_STRAIN
    panels = [(f["x"], f["body"], von_mises_stress(f["S"]) / 1e6 if elastic else f["eps_p"], limits,
               f"t = {_time_label(float(f['time']), float(frames[-1]['time']))}") for f in frames]
    aspect = (hi[1] - lo[1]) / (hi[0] - lo[0])
    stacked = aspect < FLAT_SCENE  # a long flat scene (a Taylor bar and its image) reads better frame above frame
    figsize = (8.0, len(frames) * (6.0 * aspect + 0.45) + 1.0) if stacked else (2.2 * len(frames) + 1.2, min(2.2 * aspect, 7) + 0.8)
    _draw_strain_panels(panels, dx, path, figsize, title, sharey=True, note=slice_note, stacked=stacked,
                        shading=shading)


FLAT_SCENE = 0.35  # height / width below which the frames are stacked


def _time_label(t, end):
    """t in ms, or in us for a run that ends within a millisecond."""
    return f"{t * 1e6:.3g} µs" if end < 1e-3 else f"{t * 1e3:.3g} ms"


def plot_plastic_strain_history(history, body_names, path, title=""):
    """Maximum plastic strain of each body against time (like Cleary 2009 Fig. 5)."""
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    for name in body_names:
        ax.plot(history["time"] * 1e3, history[f"max_eps_p_{name}"], label=name)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("maximum plastic strain")
    ax.set_xlim(0, max(history["time"][-1] * 1e3, 1e-3))  # a run stopped at its first step has one row
    ax.set_ylim(bottom=0)
    ax.legend()
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    io.save_figure(fig, path)
    plt.close(fig)


def _numeric(values):
    """The swept values as numbers, or None if some value is text (a formulation, a name)."""
    try:
        return np.array([float(v) for v in values])
    except (TypeError, ValueError):
        return None


def _sweep_axis(ax, values):
    """Positions of the swept values along x, and the plotting function for that axis: the values on
    a log axis when all are positive numbers, on a linear one when some are not positive, and values
    that are not all numbers at 0, 1, 2, ... in the order given, each labelled."""
    numbers = _numeric(values)
    if numbers is None:
        ax.set_xticks(range(len(values)), labels=[str(v) for v in values])
        return np.arange(len(values), dtype=float), ax.plot
    return numbers, ax.semilogx if np.all(numbers > 0) else ax.plot


def plot_sweep_restitution(rows, param, path, title=""):
    """Coefficient of restitution against the swept parameter, log axis (like Cleary 2009 Figs. 6, 15);
    a linear axis when some value is not positive, one labelled place per value when they are text.

    Cases without a coefficient (the projectile never separated, or went on through) are marked along
    the bottom axis.
    """
    cor = np.array([np.nan if row["coefficient_of_restitution"] in (None, "") else float(row["coefficient_of_restitution"])
                    for row in rows])
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    values, draw = _sweep_axis(ax, [row["value"] for row in rows])
    order = np.argsort(values)
    draw(values[order], cor[order], "o-", label="coefficient of restitution")
    separated = np.array([row.get("separated") in (True, "True") for row in rows])
    for missing, marker, label in ((np.isnan(cor) & ~separated, "x", "not separated (no COR)"),
                                   (np.isnan(cor) & separated, "v", "went on through (no COR)")):
        if missing.any():
            draw(values[missing], np.zeros(missing.sum()), marker, color="C3", label=label)
    ax.set_xlabel(param)
    ax.set_ylabel("coefficient of restitution")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    if title:
        ax.set_title(title, fontsize=10)
    io.save_figure(fig, path)
    plt.close(fig)


UNITS = {"yield_stress": "Pa", "hardening_modulus": "Pa", "bulk_modulus": "Pa", "shear_modulus": "Pa",
         "density": "kg/m³", "angle": "degrees", "spin": "rad/s", "resolution": "m", "end_time": "s"}


def _value_label(value):
    """A swept value for a legend, every number in the same notation: 1e+05 and 1e+07, not 100000 and
    1e+07; text as it is."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        return str(value)
    if number == 0 or 1e-2 <= abs(number) < 1e3:
        return f"{number:.3g}"
    return re.sub(r"\.?0+e", "e", f"{number:.2e}")


def plot_sweep_strain_histories(rows, histories, body, param, path, title=""):
    """Maximum plastic strain of ``body`` against time, one curve per case (like Figs. 5, 8, 14)."""
    fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
    numbers = _numeric([row["value"] for row in rows])
    order = range(len(rows)) if numbers is None else np.argsort(numbers)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(rows)))
    for colour, k in zip(colours, order):
        history = histories[k]
        ax.plot(history["time"] * 1e3, history[f"max_eps_p_{body}"], color=colour, label=_value_label(rows[k]["value"]))
    ax.set_xlabel("time (ms)")
    ax.set_ylabel(f"maximum plastic strain of the {body}")
    ax.set_ylim(bottom=0)
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    key = param.split(".")[-1]
    ax.legend(title=f"{key} ({UNITS[key]})" if key in UNITS else key, fontsize=8, ncol=2)
    if title:
        ax.set_title(title, fontsize=10)
    io.save_figure(fig, path)
    plt.close(fig)


def plot_final_shapes(snapshots, labels, dx, path, body=None, title="", reference_x=None, shading=PLASTIC_STRAIN):
    """Final shapes side by side, shaded by plastic strain on one colour scale (like Figs. 4, 7, 9, 12),
    or with ``shading = VON_MISES`` by von Mises stress (a body that did not yield).

    ``body`` restricts each panel to one body (by name); each panel is centred on what it shows. In 3-D
    each panel is the mid-plane slice (:func:`mid_plane_slice`) of ``reference_x``, one (N, d) array of
    positions per snapshot (the particles that started in the mid-plane layer, which stay a solid
    section however much the flow has stirred the layers), or by default of its snapshot's own positions.
    """
    shapes, slice_note = [], ""
    for number, snapshot in enumerate(snapshots):
        sliced_at = snapshot["x"] if reference_x is None else reference_x[number]
        (snapshot,), slice_note = _slice_frames([snapshot], sliced_at, dx)
        names = [str(n) for n in snapshot["body_names"]]
        mask = np.ones(len(snapshot["x"]), bool) if body is None else snapshot["body"] == names.index(body)
        values = von_mises_stress(snapshot["S"]) / 1e6 if shading == VON_MISES else snapshot["eps_p"]
        shapes.append((snapshot["x"][mask], snapshot["body"][mask], values[mask]))
    half_span = max(float(np.ptp(x, axis=0).max()) for x, _, _ in shapes) / 2 + dx
    panels = []
    for (x, body_of, strain), label in zip(shapes, labels):
        centre = 0.5 * (x.min(axis=0) + x.max(axis=0))
        limits = ((centre[0] - half_span, centre[0] + half_span), (centre[1] - half_span, centre[1] + half_span))
        panels.append((x, body_of, strain, limits, label))
    _draw_strain_panels(panels, dx, path, (2.6 * len(panels) + 1.2, 3.4), title, note=slice_note, shading=shading)
