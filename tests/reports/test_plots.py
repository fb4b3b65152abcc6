"""Figures: the arrows and pixels behind a figure equal the strategy and value arrays."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from secplan.models.game import Owner
from secplan.models.grid import GridWorld, compile_grid
from secplan.reports.plots.curves import draw_learning_curve, draw_surrogate_vs_exact
from secplan.reports.plots.modes import follow_word, grid_attacker, grid_controller, grid_values
from secplan.reports.plots.strategy import draw_strategy
from secplan.reports.plots.values import draw_difference, draw_values
from secplan.verify.automata.dra import DRA
from secplan.verify.problem.product import build_product

# (U, V) of N, S, E, W in (column, row) data coordinates, written out by hand
UV = {0: (0.0, -1.0), 1: (0.0, 1.0), 2: (1.0, 0.0), 3: (-1.0, 0.0)}


def _seen_anomaly_dra(ap):
    """Two modes: 0 until the first anomaly, then 1 for ever."""
    return DRA.from_function(ap, 2, 0, 1, lambda q, l: (1 if q == 1 or "anomaly" in l else 0, 0))


@pytest.fixture(scope="module")
def setting():
    world = GridWorld((3, 4), labels={(0, 1): {"b"}, (2, 3): {"c"}}, obstacles={(1, 1)})
    gg = compile_grid(world)
    dra = _seen_anomaly_dra(gg.game.ap)
    P = build_product(gg.game, dra, initial=np.arange(gg.game.num_states))
    rng = np.random.default_rng(7)
    k = np.diff(P.row_start)
    ctrl = np.where(P.owner == Owner.CONTROLLER, rng.integers(0, 4, P.num_states), -1)
    att = np.where(P.owner == Owner.ATTACKER, rng.integers(0, 4, P.num_states), -1)
    assert np.all(k[P.owner != Owner.NATURE] == 4)
    return gg, P, ctrl, att


def test_mode_is_found_by_following_letters(setting):
    gg, P, _, _ = setting
    assert follow_word(P.dra, [{"b"}, set()]) == 0
    assert follow_word(P.dra, [{"b"}, {"anomaly"}, {"c"}]) == 1


@pytest.mark.parametrize("q", [0, 1])
def test_arrows_equal_strategy(setting, q):
    gg, P, ctrl, att = setting
    world, layout = gg.world, gg.layout
    gc = grid_controller(P, layout, ctrl, q)
    ga = grid_attacker(P, layout, gc, att, q)
    fig, ax = plt.subplots()
    quivers = draw_strategy(ax, gc, ga)
    qc, qa = quivers["controller"], quivers["attacker"]
    # independent expectation, cell by cell through the product index
    want_c, want_a = {}, {}
    for (r, c) in world.cells():
        n = P.index.encode(layout.controller_state((r, c)), q)
        if n < 0:
            continue
        a = int(ctrl[n])
        want_c[(c, r)] = UV[a]
        m = P.index.encode(layout.attacker_state((r, c), a), q)
        b = int(att[m])
        if b != a:
            want_a[(c, r)] = UV[b]
    got_c = {(float(x), float(y)): (float(u), float(v)) for x, y, u, v in zip(qc.X, qc.Y, qc.U, qc.V)}
    got_a = {(float(x), float(y)): (float(u), float(v)) for x, y, u, v in zip(qa.X, qa.Y, qa.U, qa.V)}
    assert got_c == {(float(x), float(y)): uv for (x, y), uv in want_c.items()}
    assert got_a == {(float(x), float(y)): uv for (x, y), uv in want_a.items()}
    assert len(got_c) == len(world.cells())  # every free cell exists in both modes
    assert (1.0, 1.0) not in got_c  # the obstacle has no arrow
    assert matplotlib.colors.to_hex(qc.get_facecolor()[0]) == "#000000"
    assert matplotlib.colors.to_hex(qa.get_facecolor()[0]) == "#ff0000"
    plt.close(fig)


def test_value_map_pixels_and_colorbar(setting):
    gg, P, _, _ = setting
    vals = np.linspace(0, 1, P.num_states)
    g = grid_values(P, gg.layout, vals, 1)
    fig, ax = plt.subplots()
    draw_values(ax, g)
    img = ax.images[0].get_array()
    assert img.mask[1, 1] and np.isnan(g[1, 1])  # obstacle is blank
    n = P.index.encode(gg.layout.controller_state((2, 3)), 1)
    assert img[2, 3] == pytest.approx(vals[n])
    assert len(fig.axes) == 2  # colour bar
    plt.close(fig)
    fig, ax = plt.subplots()
    draw_difference(ax, np.array([[0.5, 0.2]]), np.array([[0.25, 0.4]]))
    d = ax.images[0]
    assert d.get_array().tolist() == [[0.25, pytest.approx(-0.2)]]
    assert d.norm.vmin == pytest.approx(-0.25) and d.norm.vmax == pytest.approx(0.25)
    plt.close(fig)


def test_learning_curve_band_and_scatter():
    fig, ax = plt.subplots()
    vals = np.array([[0.0, 0.4, 0.8], [0.2, 0.6, 0.6]])
    draw_learning_curve(ax, np.array([10, 20, 30]), vals, exact=0.7)
    assert ax.lines[0].get_ydata().tolist() == pytest.approx([0.1, 0.5, 0.7])
    band = ax.collections[0].get_paths()[0].vertices
    assert band[:, 1].min() == pytest.approx(0.0) and band[:, 1].max() == pytest.approx(0.8)
    plt.close(fig)
    fig, ax = plt.subplots()
    draw_surrogate_vs_exact(ax, np.array([0.1, np.nan, 0.9]), np.array([0.2, 0.5, 1.0]))
    pts = ax.collections[0].get_offsets()
    assert np.asarray(pts).tolist() == [[0.2, 0.1], [1.0, 0.9]]
    plt.close(fig)


def test_indifferent_deviations_get_their_own_pale_layer():
    ctrl = np.array([[2, 2, 1]])
    att = np.array([[3, 2, 0]])  # deviations at (0,0) and (0,2); (0,1) is no attack
    idle = np.array([[False, False, True]])
    fig, ax = plt.subplots()
    quivers = draw_strategy(ax, ctrl, att, indifferent=idle)
    qa, qi = quivers["attacker"], quivers["indifferent"]
    assert list(zip(qa.X, qa.Y, qa.U, qa.V)) == [(0.0, 0.0, -1.0, 0.0)]
    assert list(zip(qi.X, qi.Y, qi.U, qi.V)) == [(2.0, 0.0, 0.0, -1.0)]
    plt.close(fig)


# -- library code leaves global state alone (F17, F20) ------------------------------------------


def test_report_figures_leave_pyplot_and_the_backend_alone(tmp_path):
    from secplan.reports.figures import panels
    from secplan.reports.render import agg_figure, save_figure

    backend, open_figures = matplotlib.get_backend(), plt.get_fignums()
    fig, axes = panels(3)
    assert len(axes) == 3 and fig.canvas.manager is None
    draw_values(axes[0], np.eye(2))
    path = save_figure(fig, tmp_path / "panels.png")
    fig, ax = agg_figure(figsize=(2, 1))
    assert fig.get_size_inches().tolist() == [2.0, 1.0]
    assert plt.get_fignums() == open_figures and matplotlib.get_backend() == backend
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # and no library module switches the backend or makes figures through pyplot (doctests aside)
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    for f in sorted(p for d in ("models", "verify", "learning", "reports", "src") for p in (root / d).rglob("*.py")):
        code = [line for line in f.read_text().splitlines() if not line.lstrip().startswith(">>>")]
        assert not any(s in line for line in code for s in ("matplotlib.use(", "plt.subplots(", "plt.figure(")), f


def test_public_registries_are_read_only():
    from secplan.reports.cases import PAPER_CASE_REPORTS
    from secplan.reports.studies.pipeline import BUDGETS

    assert sorted(BUDGETS) == ["paper", "quick"] and sorted(PAPER_CASE_REPORTS) == ["sequence", "surveillance"]
    for registry in (BUDGETS, PAPER_CASE_REPORTS):
        with pytest.raises(TypeError):
            registry["new"] = None
