"""load_model: case-study names, grid specs, PRISM files and the errors for everything else."""

from pathlib import Path

import pytest

from secplan.models.model import ModelError, load_model

ROOT = Path(__file__).resolve().parents[2]


def test_case_study_models():
    m = load_model("surveillance")
    assert m.kind == "case study" and m.grid is not None and m.game is m.grid.game
    assert m.grid.layout.cell_of(int(m.initial[0])) == (2, 3)
    assert m.phi_ids == "F(anomaly & X(anomaly & X F[0..1](attack & X F attack)))"
    assert m.formula == f"({m.phi_ids}) | (GF b & GF c & FG d)"
    r = load_model("sequence", ids="reference")
    assert r.ids == "reference" and r.phi_ids.startswith("F(anomaly & X anomaly & ((X X attack")
    assert r.grid.layout.cell_of(int(r.initial[0])) == (3, 1)


def test_spec_model_has_file_origins():
    p = ROOT / "examples" / "sequence.toml"
    m = load_model(str(p))
    assert m.kind == "grid spec" and m.name == "sequence"
    assert m.formula == load_model("sequence").formula
    assert m.formula_origin == f"{p} line 22 (formulas.ids.paper) | line 19 (formulas.task)"
    assert load_model(str(p), ids="reference").formula_origin.startswith(f"{p} line 23 (formulas.ids.reference)")


def test_spec_without_ids(tmp_path):
    p = tmp_path / "g.toml"
    p.write_text('[grid]\nshape = [2, 2]\n[labels]\ng = [[1, 1]]\n[formulas]\ntask = "F g"\n')
    m = load_model(str(p))
    assert m.formula == "F g" and m.phi_ids is None and m.formula_origin == f"{p} line 6 (formulas.task)"
    assert m.game.counts()["controller"] == 4


@pytest.mark.requires_stormpy
def test_prism_model():
    m = load_model(str(ROOT / "tests/models/data/two_players.smg"), controller="intruder")
    assert m.kind == "prism" and m.grid is None and m.formula is None and m.players == ("robot", "intruder")
    assert m.game.player_names[0] == "intruder"


def test_errors(tmp_path):
    with pytest.raises(ModelError, match=r"unknown model 'surv': not a case study \(known: sequence, surveillance\)"):
        load_model("surv")
    with pytest.raises(ModelError, match=r"missing.toml: no such file"):
        load_model(str(tmp_path / "missing.toml"))
    (tmp_path / "m.json").write_text("{}")
    with pytest.raises(ModelError, match=r"m.json: unsupported model file type '.json'"):
        load_model(str(tmp_path / "m.json"))
    with pytest.raises(ModelError, match="unknown phi_ids variant 'both'"):
        load_model("surveillance", ids="both")
    with pytest.raises(ModelError, match="--controller applies to PRISM-games models only"):
        load_model("surveillance", controller="robot")
