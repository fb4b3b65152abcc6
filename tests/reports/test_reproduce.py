"""``secplan reproduce``: the quick surveillance run end to end in a subprocess, and the same
report for a PRISM-games model with a formula."""

import csv
import html.parser
import json

import pytest

from secplan_testkit.cli import secplan
from secplan_testkit.data import data_file

pytestmark = pytest.mark.slow


class _Images(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.ids = [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.srcs.append(a["src"])
        if "id" in a:
            self.ids.append(a["id"])


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "surveillance"
    return out, secplan("reproduce", "surveillance", "--budget", "quick", "--out", str(out))


@pytest.fixture(scope="module")
def solved():
    r = secplan("solve", "surveillance", "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _rows(out):
    with open(out / "results.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_quick_run_writes_every_file(quick):
    out, r = quick
    assert r.returncode == 0, r.stderr[-3000:]
    for name in ("index.html", "index.md", "results.csv", "manifest.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    p = _Images()
    p.feed((out / "index.html").read_text())
    assert "headline" in p.ids and "results" in p.ids and "claims" in p.ids
    pngs = sorted(f.name for f in (out / "figures").glob("*.png"))
    assert sorted(s.split("/")[-1] for s in p.srcs) == pngs
    for src in p.srcs:
        assert (out / src).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for fig in ("fig1_exact.png", "fig1_surrogate.png", "fig1_learned.png", "learning_curve.png",
                "values_exact_vs_learned.png", "surrogate_vs_exact.png"):
        assert fig in pngs


def test_results_csv_values_are_probabilities_and_gaps_consistent(quick):
    out, r = quick
    rows = _rows(out)
    assert len(rows) == 63
    for row in rows:
        exact, cert, cmin = (float(row[k]) for k in ("exact_value", "learned_certified", "learned_certified_min"))
        for v in (exact, cert, cmin, float(row["surrogate_greedy_certified"])):
            assert 0.0 <= v <= 1.0
        assert cmin <= cert + 1e-12
        assert float(row["gap"]) == pytest.approx(exact - cert, abs=1e-12)
        # no controller beats the game value in the worst case
        assert cert <= exact + 1e-9 and float(row["surrogate_greedy_certified"]) <= exact + 1e-9


def test_learned_means_the_certified_preset_and_every_strategy_is_storm_checked_or_listed(quick):
    out, r = quick
    man = json.loads((out / "manifest.json").read_text())
    head = man["headline"]
    # surveillance: the game value is 0 from every cell, so every controller's certified value is 0
    assert head["learned (certified preset): certified value, mean (min, max) of 3 seeds"] == "0.0000 (0.0000, 0.0000)"
    assert head["paper recipe (paper preset): certified value, mean (min, max) of 3 seeds"] == "0.0000 (0.0000, 0.0000)"
    assert man["learning"]["runs"] == [f"runs/certified/seed-{k}" for k in range(3)]
    assert man["learning"]["paper_recipe"]["runs"] == [f"runs/seed-{k}" for k in range(3)]
    assert all(float(row["paper_recipe_certified"]) == 0.0 for row in _rows(out))
    for k in range(3):
        assert f"learned, seed {k}: exact worst-case value 0.000000" in r.stdout
        assert f"paper recipe, seed {k}: exact worst-case value 0.000000" in r.stdout
    storm = man["storm"]
    named = storm["checked"] + [n.split(": ")[0] for n in storm["not_checked"]]
    every = ["exact optimal", "surrogate greedy"] + [f"{w}, seed {k}" for w in ("learned", "paper recipe") for k in range(3)]
    assert sorted(named) == sorted(every)
    for k in (1, 2):
        assert f"learned, seed {k}: not sent to Storm" in storm["summary"]


def test_exact_values_equal_solve_json(quick, solved):
    out, _ = quick
    cells = solved["cell_values"]
    rows = _rows(out)
    for row in rows:
        r, c = int(row["row"]), int(row["column"])
        assert float(row["exact_value"]) == pytest.approx(cells[r][c], abs=1e-9), (r, c)
    man = json.loads((out / "manifest.json").read_text())
    assert man["exact"]["value"] == pytest.approx(solved["value"], abs=1e-9)
    assert man["sizes"]["product_states"] == solved["product_states"]


def test_value_zero_or_one_is_explained_exactly_when_it_happens(quick, solved):
    out, _ = quick
    text = (out / "index.html").read_text()
    v = solved["value"]
    extreme = v <= 1e-9 or v >= 1 - 1e-9
    assert ("Why the exact value is" in text) == extreme
    if extreme:
        assert "why_value.png" in text


def test_claims_in_manifest_name_their_strategy(quick):
    out, _ = quick
    man = json.loads((out / "manifest.json").read_text())
    claims = man["claims"]
    keys = {(c["key"], c["strategy"]) for c in claims}
    for strategy in ("exact optimal", "surrogate greedy", "learned, seed 0"):
        assert ("long-path", strategy) in keys and ("attacker-quiet", strategy) in keys
    for c in claims:
        assert c["holds"] is not None, c  # every surveillance claim has its evidence (a path, attacked cells)
        if c["key"] == "attacker-quiet":
            n = c["numbers"]
            # "quiet" = the attacker acts on fewer than half of the path's first cells
            assert 0 <= n["attacked_first"] <= min(n["first_cells"], n["attacked_total"]) <= n["moves"]
            assert c["holds"] == (n["attacked_first"] < n["first_cells"] / 2), c
        if c["key"] == "long-path":
            cells = c["numbers"]["cells"]
            assert cells[0] == [2, 3]  # starts at b
            assert c["holds"] == (cells[-1] == [4, 3] and [3, 3] not in cells and len(cells) - 1 > 2)
    # the quick budget's learning configuration is recorded as run
    assert (man["learning"]["config"]["episodes"], man["learning"]["config"]["steps"]) == (2**14, 2**9)


PRISM = """smg
player robot
  [north], [south], [wait]
endplayer
player intruder
  [block], [pass]
endplayer
module grid
  s : [0..4] init 0;
  [north] s=0 -> 0.25:(s'=1) + 0.75:(s'=2);
  [south] s=0 -> (s'=3);
  [wait]  s=0 -> (s'=0);
  [block] s=1 -> (s'=3);
  [pass]  s=1 -> 0.5:(s'=2) + 0.5:(s'=4);
  [wait]  s=2 -> (s'=2);
  [wait]  s=3 -> (s'=3);
endmodule
label "goal" = s=2;
"""


def test_prism_model_gets_the_same_report_without_grid_figures(tmp_path):
    model = tmp_path / "two.prism"
    model.write_text(PRISM)
    out = tmp_path / "report"
    r = secplan("reproduce", str(model), "--formula", "F goal", "--seeds", "1", "--storm-timeout", "45",
                "--out", str(out))
    assert r.returncode == 0, r.stderr[-3000:]
    rows = _rows(out)
    man = json.loads((out / "manifest.json").read_text())
    assert man["budget"]["storm_timeout"] == 45.0
    storm = man["storm"]
    named = storm["checked"] + [n.split(": ")[0] for n in storm["not_checked"]]
    assert sorted(named) == ["exact optimal", "learned, seed 0", "paper recipe, seed 0", "surrogate greedy"]
    # hand-solved: from s=0 north reaches goal w.p. 0.75 (the intruder blocks), wait and south never;
    # the robot's other states are the goal loop (1) and the trap loop (0)
    assert man["exact"]["value"] == pytest.approx(0.75, abs=1e-9)
    assert sorted(round(float(row["exact_value"]), 9) for row in rows) == [0.0, 0.75, 1.0]
    for row in rows:
        assert 0.0 <= float(row["learned_certified"]) <= float(row["exact_value"]) + 1e-9
    names = {f.name for f in (out / "figures").glob("*.png")}
    assert not any(n.startswith(("fig1", "fig2", "strategy_", "why_value")) for n in names)
    assert "learning_curve.png" in names
    assert (out / "index.html").is_file() and (out / "manifest.json").is_file()


@pytest.mark.parametrize("flags, message", [
    (["--storm-timeout", "0"], "error: --storm-timeout 0: must be a positive number of seconds"),
    (["--storm-timeout", "nan"], "error: --storm-timeout nan: must be a positive number of seconds"),
    (["--no-storm", "--storm-timeout", "5"], "argument --storm-timeout: not allowed with argument --no-storm"),
])
def test_storm_options_are_checked_before_any_work(tmp_path, flags, message):
    out = tmp_path / "x"
    r = secplan("reproduce", "surveillance", *flags, "--out", str(out))
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert not out.exists()


def test_unknown_model_is_bad_input(tmp_path):
    r = secplan("reproduce", "no-such-model", "--out", str(tmp_path / "x"))
    assert r.returncode == 2
    assert "error: unknown model 'no-such-model': not a case study (known: sequence, surveillance)" in r.stderr


TINY = data_file("tiny_3x4.toml").read_text()


def test_toml_grid_without_ids_gets_grid_figures_and_value_zero(tmp_path):
    """Without an IDS the attacker executes any action unpunished, so it can walk the robot into
    x (entered with probability 0.8 per try) from every cell: the value is 0 everywhere."""
    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY)
    out = tmp_path / "report"
    r = secplan("reproduce", str(spec), "--seeds", "1", "--no-storm", "--out", str(out))
    assert r.returncode == 0, r.stderr[-3000:]
    assert "Storm cross-check: not checked (skipped): --no-storm was given" in r.stdout
    rows = _rows(out)
    assert len(rows) == 12
    assert all(float(row["exact_value"]) == 0.0 for row in rows)
    assert not any("-0.0" in v for row in rows for v in row.values())
    names = {f.name for f in (out / "figures").glob("*.png")}
    assert {"strategy_exact.png", "strategy_learned.png", "why_value.png", "values_exact_vs_learned.png"} <= names
    assert not any(n.startswith(("fig1", "fig2")) for n in names)
    man = json.loads((out / "manifest.json").read_text())
    assert man["claims"] == []  # the paper's claims are about the two case studies only
