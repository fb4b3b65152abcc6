"""A model declares the paper case it reproduces (``CaseStudy.paper_case``); the report reads the
declaration, never the model's name."""

import pytest

from secplan.models.casestudies import case_study
from secplan.models.model import load_model
from secplan.models.spec import SpecError, dumps_spec, loads_spec
from secplan.reports.cases import panel_modes, paper_case

SPEC = """name = "{name}"
{decl}
[grid]
shape = [7, 9]
initial = [2, 3]
[labels]
b = [[2, 3]]
c = [[4, 3]]
d = [[1, 1]]
[formulas]
task = "GF b & GF c"
"""


def _model(tmp_path, name, decl=""):
    p = tmp_path / "m.toml"
    p.write_text(SPEC.format(name=name, decl=decl))
    return load_model(str(p))


def test_built_in_case_studies_declare_their_case():
    assert paper_case(load_model("surveillance")).figure == "fig1"
    assert paper_case(load_model("sequence")).figure == "fig2"


def test_name_prefix_alone_selects_no_claims(tmp_path):
    m = _model(tmp_path, "surveillance-variant")
    assert paper_case(m) is None
    assert [p.key for p in panel_modes(m)] == ["initial"]


def test_declared_case_is_used_whatever_the_name(tmp_path):
    m = _model(tmp_path, "my-grid", 'paper_case = "surveillance"')
    assert paper_case(m).name == "surveillance"
    assert [p.key for p in panel_modes(m)] == ["initial", "b_to_c", "b_to_c_anomaly"]


def test_declared_case_needs_its_labels(tmp_path):
    with pytest.raises(SpecError, match="paper_case.*needs the labels a, e"):
        _model(tmp_path, "x", 'paper_case = "sequence"')
    with pytest.raises(SpecError, match="paper_case"):
        _model(tmp_path, "x", 'paper_case = "fig1"')


def test_spec_round_trip_keeps_the_declaration():
    text = dumps_spec(case_study("surveillance"))
    assert 'paper_case = "surveillance"' in text
    assert loads_spec(text).paper_case == "surveillance"
