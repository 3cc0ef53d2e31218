"""How figures draw particles (sphref/run/plot.py): a body reads as solid material however it deforms, and
a body that has come apart shows its gap.

Each test builds a small lattice by hand, deforms it, and checks the polygons
:func:`sphref.run.plot.particle_cells` returns for it.
"""

import numpy as np
import pytest

from helpers import lattice
from sphref.run import plot

DX = 0.01


def area(polygon):
    """Area of a polygon whose vertices run anticlockwise (the shoelace formula)."""
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def one_body(x):
    return np.zeros(len(x), dtype=int)


def assert_is_rectangle(polygon, centre, half_sides):
    """``polygon`` is the axis-aligned rectangle of half-sides ``half_sides`` about ``centre``."""
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    np.testing.assert_allclose(lo, centre - half_sides, atol=1e-12)
    np.testing.assert_allclose(hi, centre + half_sides, atol=1e-12)
    assert area(polygon) == pytest.approx(4 * half_sides[0] * half_sides[1], rel=1e-9)


def test_an_undeformed_body_is_drawn_as_its_squares_of_side_dx():
    x = lattice((6, 4), DX)
    for centre, cell in zip(x, plot.particle_cells(x, one_body(x), DX)):
        assert_is_rectangle(cell, centre, np.array([DX / 2, DX / 2]))


def test_rows_squeezed_together_and_pulled_apart_are_drawn_without_gaps():
    # the flattened projectile: the same volume per particle, rows 0.6 dx apart along x and dx / 0.6
    # along y. Squares of side dx would overlap along x and leave streaks 0.67 dx wide along y.
    squeeze = np.array([0.6, 1 / 0.6])
    x = lattice((8, 5), DX) * squeeze
    cells = plot.particle_cells(x, one_body(x), DX)
    for centre, cell in zip(x, cells):
        assert_is_rectangle(cell, centre, squeeze * DX / 2)
    # so the cells, which never overlap, cover the body's whole outline
    outline = (8 * 0.6 * DX) * (5 * DX / 0.6)
    assert sum(area(cell) for cell in cells) == pytest.approx(outline, rel=1e-9)


def test_a_rotated_body_is_drawn_as_its_rotated_squares():
    angle = np.radians(30.0)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    x = lattice((5, 5), DX) @ rotation.T
    for centre, cell in zip(x, plot.particle_cells(x, one_body(x), DX)):
        assert area(cell) == pytest.approx(DX**2, rel=1e-9)
        np.testing.assert_allclose(np.linalg.norm(cell - centre, axis=1), DX / np.sqrt(2), rtol=1e-9)


def test_a_body_come_apart_shows_its_gap():
    # two pieces of one body whose facing rows are 3 dx apart (2h: they no longer interact)
    left = lattice((4, 6), DX)
    right = left + np.array([4 * DX + 2 * DX, 0.0])
    x = np.vstack([left, right])
    cells = plot.particle_cells(x, one_body(x), DX)
    left_edge, right_edge = left[:, 0].max() + DX / 2, right[:, 0].min() - DX / 2
    assert right_edge - left_edge == pytest.approx(2 * DX)
    for k, cell in enumerate(cells):
        if k < len(left):
            assert cell[:, 0].max() <= left_edge + 1e-12
        else:
            assert cell[:, 0].min() >= right_edge - 1e-12


def test_bodies_in_contact_are_drawn_each_to_its_own_surface():
    # a projectile's face one dx from a wall's: neither body's cells reach into the other's
    wall = lattice((2, 6), DX)
    block = lattice((3, 2), DX) + np.array([2.5 * DX, 0.0])
    x = np.vstack([wall, block])
    body = np.repeat([0, 1], [len(wall), len(block)])
    for centre, cell in zip(x, plot.particle_cells(x, body, DX)):
        assert_is_rectangle(cell, centre, np.array([DX / 2, DX / 2]))


@pytest.mark.parametrize("n", [1, 2, 3])
def test_a_particle_with_few_neighbours_stays_within_about_dx(n):
    x = np.column_stack([np.arange(n) * DX, np.zeros(n)])
    for centre, cell in zip(x, plot.particle_cells(x, one_body(x), DX)):
        assert np.linalg.norm(cell - centre, axis=1).max() <= DX / np.cos(np.pi / 24) + 1e-12
        assert area(cell) > 0


def test_figures_draw_the_cells(tmp_path, monkeypatch):
    x = lattice((8, 5), DX) * np.array([0.6, 1 / 0.6])
    snapshot = {"x": x, "body": one_body(x), "eps_p": np.linspace(0, 1, len(x)), "time": np.array(0.0),
                "body_names": np.array(["block"]), "S": np.zeros((len(x), 3, 3)), "sigma_y": np.full(len(x), 1e6)}
    drawn = []
    draw = plot._particle_patches

    def recording_draw(*args):
        collection = draw(*args)
        drawn.append([path.vertices for path in collection.get_paths()])
        return collection

    monkeypatch.setattr(plot, "_particle_patches", recording_draw)
    plot.plot_snapshots([snapshot], DX, tmp_path / "frames.png")
    cells = plot.particle_cells(x, one_body(x), DX)
    assert len(drawn) == 1 and len(drawn[0]) == len(cells)
    for vertices, cell in zip(drawn[0], cells):
        np.testing.assert_allclose(vertices[: len(cell)], cell)  # a path may repeat its first vertex to close
    assert (tmp_path / "frames.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_3d_figure_draws_each_body_s_layer_nearest_the_mid_plane():
    # z from -1.5 dx to 1.5 dx: the mid-plane is z = 0. The plate's layers sit at +-0.5 dx and +-1.5 dx
    # (it has no layer at 0), the block's at 0 and +-dx: each body is drawn by one whole layer.
    plate = lattice((2, 6, 4), DX)
    block = lattice((3, 2, 3), DX) + np.array([3 * DX, 0.0, 0.0])
    x = np.vstack([plate, block])
    body = np.repeat([0, 1], [len(plate), len(block)])
    mask, z_mid = plot.mid_plane_slice(x, body, DX)
    assert z_mid == pytest.approx(0.0, abs=1e-15)
    assert mask[body == 0].sum() == 2 * 6 and np.allclose(x[mask & (body == 0), 2], -0.5 * DX)
    assert mask[body == 1].sum() == 3 * 2 and np.allclose(x[mask & (body == 1), 2], 0.0)


def test_a_body_that_does_not_cross_the_mid_plane_is_left_out():
    column = lattice((2, 2, 5), DX)  # z from -2 dx to 2 dx
    aside = lattice((2, 2, 1), DX) + np.array([5 * DX, 0.0, 2 * DX])  # one layer, 2 dx from the mid-plane
    x = np.vstack([column, aside])
    body = np.repeat([0, 1], [len(column), len(aside)])
    mask, _ = plot.mid_plane_slice(x, body, DX)
    assert mask[body == 0].sum() == 4 and not mask[body == 1].any()


def test_a_3d_run_s_frames_draw_the_same_slice_in_every_frame(tmp_path, monkeypatch):
    x0 = lattice((8, 5, 3), DX)
    later = x0 * np.array([0.6, 1 / 0.6, 1.0])  # flattened as in the 2-D test
    later[:, 2] += 0.4 * DX * np.sin(np.arange(len(x0)))  # and moved in z by up to 0.4 dx: layers no longer flat
    snapshots = [{"x": x, "body": one_body(x), "eps_p": np.linspace(0, 1, len(x)), "time": np.array(t),
                  "body_names": np.array(["block"]), "S": np.zeros((len(x), 3, 3)), "sigma_y": np.full(len(x), 1e6)}
                 for x, t in ((x0, 0.0), (later, 1e-3))]
    drawn, titles = [], []
    draw, save = plot._particle_patches, plot.io.save_figure

    def recording_draw(*args):
        collection = draw(*args)
        drawn.append([path.vertices for path in collection.get_paths()])
        return collection

    def recording_save(fig, path):
        titles.append(fig._suptitle.get_text())
        save(fig, path)

    monkeypatch.setattr(plot, "_particle_patches", recording_draw)
    monkeypatch.setattr(plot.io, "save_figure", recording_save)
    plot.plot_snapshots(snapshots, DX, tmp_path / "frames.png", title="scene")
    middle = np.isclose(x0[:, 2], 0.0)  # the particles of the middle layer at t = 0, in both frames
    assert len(drawn) == 2
    for vertices, x in zip(drawn, (x0, later)):
        cells = plot.particle_cells(x[middle, :2], one_body(x[middle]), DX)
        assert len(vertices) == len(cells) == 8 * 5
        for drawn_cell, cell in zip(vertices, cells):
            np.testing.assert_allclose(drawn_cell[: len(cell)], cell)
    title = " ".join(titles[0].split())  # the note under the title is wrapped to the figure's width
    assert title.startswith("scene 3-D scene, slice z = 0 m") and "(40 of 120 particles drawn)" in title
    assert (tmp_path / "frames.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _snapshot(sigma_y, time):
    x = lattice((4, 4), 0.01)
    S = np.zeros((len(x), 3, 3))
    S[:, 0, 1] = S[:, 1, 0] = 1e6 * np.arange(len(x))  # von Mises sqrt(3) |S_xy|
    return {"x": x, "body": np.zeros(len(x), dtype=int), "eps_p": np.zeros(len(x)), "S": S,
            "sigma_y": np.full(len(x), sigma_y), "time": time, "body_names": np.array(["ring"])}


@pytest.mark.parametrize("sigma_y, shading", [(np.inf, plot.VON_MISES), (5e6, plot.PLASTIC_STRAIN)])
def test_frames_are_shaded_by_von_mises_stress_where_nothing_can_yield(tmp_path, monkeypatch, sigma_y, shading):
    drawn = {}

    def record(panels, dx, path, figsize, title, **options):
        drawn["values"], drawn["shading"] = panels[-1][2], options["shading"]

    monkeypatch.setattr(plot, "_draw_strain_panels", record)
    plot.plot_snapshots([_snapshot(sigma_y, 0.0), _snapshot(sigma_y, 1e-3)], 0.01, tmp_path / "frames.png")
    assert drawn["shading"] == shading
    expected = np.sqrt(3) * np.arange(16) if shading == plot.VON_MISES else np.zeros(16)
    np.testing.assert_allclose(drawn["values"], expected)


@pytest.mark.parametrize("shading", [plot.VON_MISES, plot.PLASTIC_STRAIN])
def test_final_shapes_are_shaded_as_asked(tmp_path, monkeypatch, shading):
    drawn = {}

    def record(panels, dx, path, figsize, title, **options):
        drawn["values"], drawn["shading"] = panels[-1][2], options["shading"]

    monkeypatch.setattr(plot, "_draw_strain_panels", record)
    plot.plot_final_shapes([_snapshot(5e6, 0.0)], ["end"], 0.01, tmp_path / "shapes.png", shading=shading)
    assert drawn["shading"] == shading
    expected = np.sqrt(3) * np.arange(16) if shading == plot.VON_MISES else np.zeros(16)
    np.testing.assert_allclose(drawn["values"], expected)
