"""Figures readable at page width (numbers in cells at least 8 pt as shown,
readable colours on every cell), a legend for the arrows, no +-1e-6 colour bar for an all-zero
difference, and controller and attacker arrows that never lie on top of each other."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from secplan.reports.figures import panels  # noqa: E402
from secplan.reports.plots.strategy import arrow_legend, draw_strategy  # noqa: E402
from secplan.reports.plots.values import MIN_TEXT_PT, PAGE_WIDTH_IN, draw_difference, draw_values  # noqa: E402


def _shown_pt(fig, text):
    return text.get_fontsize() * min(1.0, PAGE_WIDTH_IN / fig.get_figwidth())


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_numbers_in_cells_are_at_least_8_pt_at_page_width(n):
    fig, axes = panels(n)
    v = np.random.default_rng(0).random((7, 9))
    for ax in axes:
        draw_values(ax, v, annotate=True, title="t")
    assert fig.get_figwidth() <= PAGE_WIDTH_IN
    texts = [t for ax in axes for t in ax.texts]
    assert len(texts) == n * 63
    assert min(_shown_pt(fig, t) for t in texts) >= MIN_TEXT_PT
    plt.close(fig)


def test_difference_labels_are_dark_on_light_cells_and_zero_has_an_honest_scale():
    fig, ax = plt.subplots()
    a = np.array([[0.5, 0.5], [0.5, 0.9]])
    draw_difference(ax, a, a.copy() - np.array([[0.0, 0.0], [0.0, 0.4]]), annotate=True)
    colours = {t.get_text(): t.get_color() for t in ax.texts}
    assert colours["0.00"] == "black"  # white cells of the diverging map: black text (was white)
    plt.close(fig)
    fig, ax = plt.subplots()
    draw_difference(ax, a, a.copy(), annotate=True)
    im = ax.images[0]
    assert im.norm.vmax == 1.0 and im.norm.vmin == -1.0  # was +-1e-6
    assert "every difference is 0" in fig.axes[1].get_ylabel()
    plt.close(fig)


def test_attacker_arrows_never_coincide_with_the_controllers_and_have_a_legend():
    ctrl = np.array([[0, 1, 2, 3]])
    att = np.array([[1, 0, 3, 3]])  # opposite directions in the first three cells, none in the last
    fig, ax = plt.subplots()
    quivers = draw_strategy(ax, ctrl, att)
    qc, qa = quivers["controller"], quivers["attacker"]
    assert qc.pivot == qa.pivot == "tail"  # both start at the centre ...
    seg_c = {(x, y): (u, v) for x, y, u, v in zip(qc.X, qc.Y, qc.U, qc.V)}
    for x, y, u, v in zip(qa.X, qa.Y, qa.U, qa.V):
        assert seg_c[(x, y)] != (u, v)  # ... and point elsewhere: no overlapping "diamond"
    leg = arrow_legend(ax, indifferent=True)
    assert [t.get_text() for t in leg.get_texts()] == ["controller", "attacker (where it deviates)",
                                                       "attacker (no effect on the value)"]
    plt.close(fig)
