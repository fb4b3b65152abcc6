"""``secplan show``: subprocess smoke tests with checked numbers, and the grid picture."""

from pathlib import Path

import numpy as np
import pytest

from secplan_testkit.cli import secplan

ROOT = Path(__file__).resolve().parents[2]


def test_show_surveillance(tmp_path):
    r = secplan("show", "surveillance", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    # 63 cells, 4 actions, 16 action pairs per cell; entries: 252 + 1008 player entries plus
    # 2992 nature entries (distinct landing cells, counted in tests/models/test_grid.py)
    assert "states: 1323 (controller 63, attacker 252, nature 1008)" in lines
    assert "choices: 2268" in lines and "entries: 4252" in lines
    assert "atomic propositions: b, c, d, attack, anomaly" in lines
    assert "grid: 7 x 9, slip 0.2, initial cell (2, 3)" in lines
    assert "  label d: 55 cells" in lines and "  label b: (2, 3)" in lines
    assert "phi_task: GF b & GF c & FG d" in lines
    assert "formula: (F(anomaly & X(anomaly & X F[0..1](attack & X F attack)))) | (GF b & GF c & FG d)" in lines
    png = tmp_path / "surveillance.png"
    assert lines[-1] == "picture: surveillance.png"
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_show_reference_variant_and_out(tmp_path):
    r = secplan("show", "sequence", "--ids", "reference", "--out", str(tmp_path / "pics" / "s.png"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "phi_ids (reference): F(anomaly & X anomaly & ((X X attack & X X X F attack) | " \
           "(X X X attack & X X X X F attack)))" in r.stdout
    assert (tmp_path / "pics" / "s.png").stat().st_size > 5000


def test_show_prism(tmp_path):
    pytest.importorskip("stormpy")
    r = secplan("show", str(ROOT / "tests/models/data/two_players.smg"), "--controller", "intruder", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "states: 5 (controller 1, attacker 3, nature 1)" in r.stdout
    assert "players: robot, intruder (controller: intruder, attacker: robot)" in r.stdout
    assert "picture" not in r.stdout and not list(tmp_path.iterdir())


def test_show_refuses_a_prism_model_over_max_states(tmp_path):
    """Regression: show loaded PRISM-games models with no size limit (the other commands refuse one
    over --max-states before building it)."""
    pytest.importorskip("stormpy")
    model = str(ROOT / "tests/models/data/two_players.smg")
    r = secplan("show", model, "--max-states", "4", cwd=tmp_path)
    assert r.returncode == 2
    assert "two_players.smg: the model has 5 states, more than the limit of 4 states (--max-states)" in r.stderr
    assert r.stdout == "" and not list(tmp_path.iterdir())
    assert secplan("show", model, "--max-states", "5", cwd=tmp_path).returncode == 0


def test_bad_spec_exits_2(tmp_path):
    (tmp_path / "bad.toml").write_text('[grid]\nshape = [3, 3]\n[labels]\ng = [[0, 7]]\n[formulas]\ntask = "F g"\n')
    r = secplan("show", "bad.toml", cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip() == "secplan show: error: bad.toml line 4 (labels.g[0]): cell [0, 7] lies outside the 3 x 3 grid"
    assert r.stdout == ""


def test_unknown_model_exits_2(tmp_path):
    r = secplan("show", "survey", cwd=tmp_path)
    assert r.returncode == 2 and "known: sequence, surveillance" in r.stderr


def test_draw_grid_colours_and_letters():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_rgb

    from secplan.models.casestudies import case_study
    from secplan.models.grid import GridWorld
    from secplan.reports.plots.grid import INITIAL_COLOUR, OBSTACLE_COLOUR, draw_grid

    fig, ax = plt.subplots()
    out = draw_grid(ax, case_study("surveillance").world, title="surveillance")
    assert out is ax
    info = ax.secplan_grid
    assert info["texts"] == {(2, 3): "b", (4, 3): "c"} and info["regions"] == ["d"]
    rgb = ax.images[0].get_array()
    assert np.all(rgb[:, 0] == 1.0) and np.all(rgb[3, 5] == 1.0)  # outside d: white
    assert not np.allclose(rgb[0, 1], 1.0) and np.allclose(rgb[0, 1], rgb[6, 8])  # d: one tint
    assert {t.get_text() for t in ax.texts} == {"b", "c"}
    assert ax.get_ylim() == (6.5, -0.5)  # row 0 at the top
    plt.close(fig)

    w = GridWorld((2, 3), labels={(0, 0): {"g"}}, obstacles={(1, 1)}, absorbing={(0, 2)}, initial=(1, 0))
    fig, ax = plt.subplots()
    draw_grid(ax, w)
    assert np.allclose(ax.images[0].get_array()[1, 1], to_rgb(OBSTACLE_COLOUR))
    hatched = [p for p in ax.patches if p.get_hatch()]
    framed = [p for p in ax.patches if not p.get_hatch()]
    assert [(p.get_x(), p.get_y()) for p in hatched] == [(1.5, -0.5)]
    assert len(framed) == 1 and framed[0].get_xy() == pytest.approx((-0.45, 0.55))
    assert framed[0].get_edgecolor()[:3] == pytest.approx(to_rgb(INITIAL_COLOUR))
    plt.close(fig)
