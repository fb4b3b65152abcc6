"""TOML grid specs: round trips of both case studies, one test per kind of error."""

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from secplan.models.casestudies import CaseStudy, Hyperparameters, case_study
from secplan.models.grid import GridWorld
from secplan.models.spec import SpecError, dump_spec, dumps_spec, key_lines, load_spec, loads_spec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

GOOD = """\
name = "tiny"
[grid]
shape = [3, 4]
slip = 0.1
initial = [2, 0]
obstacles = [[1, 1]]
absorbing = [[0, 3]]

[labels]
g = [[0, 3]]
w = { except = [[2, 0]] }

[formulas]
task = "F g & G w"
ids = "F(anomaly & X anomaly)"

[hyper]
episodes = 1000
gamma = 0.95
"""


def write(tmp_path, text, name="spec.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# -- round trips ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["surveillance", "sequence"])
def test_examples_load_to_the_registry(name):
    cs = load_spec(EXAMPLES / f"{name}.toml")
    assert cs == case_study(name)
    assert cs.world == case_study(name).world and cs.phi_ids == case_study(name).phi_ids
    assert cs.origins["task"].endswith("(formulas.task)") and " line " in cs.origins["task"]


@pytest.mark.parametrize("name", ["surveillance", "sequence"])
def test_dump_load_round_trip(tmp_path, name):
    p = tmp_path / f"{name}.toml"
    dump_spec(case_study(name), p)
    assert load_spec(p) == case_study(name)
    # the example files are exactly what dump_spec writes
    assert p.read_text() == (EXAMPLES / f"{name}.toml").read_text()


def test_good_spec_fields(tmp_path):
    cs = load_spec(write(tmp_path, GOOD))
    w = cs.world
    assert cs.name == "tiny" and w.shape == (3, 4) and w.slip == 0.1 and w.initial == (2, 0)
    assert w.obstacles == {(1, 1)} and w.absorbing == {(0, 3)}
    assert w.label((0, 3)) == {"g", "w"} and w.label((2, 0)) == frozenset() and w.label((1, 1)) == frozenset()
    assert sum("w" in w.label(c) for c in w.cells()) == 12 - 1 - 1  # all free cells but (2, 0)
    assert cs.phi_ids == {"paper": "F(anomaly & X anomaly)", "reference": "F(anomaly & X anomaly)"}
    assert cs.hyper == Hyperparameters(episodes=1000, gamma=0.95)
    assert cs.origins["task"] == f"{tmp_path / 'spec.toml'} line 14 (formulas.task)"
    assert cs.origins["ids.reference"] == f"{tmp_path / 'spec.toml'} line 15 (formulas.ids)"
    assert loads_spec(dumps_spec(cs)) == cs


def test_name_defaults_to_file_stem(tmp_path):
    cs = load_spec(write(tmp_path, '[grid]\nshape = [1, 2]\n[formulas]\ntask = "true"\n', "my-grid.toml"))
    assert cs.name == "my-grid" and cs.phi_ids == {} and cs.world.initial == (0, 0)


# -- errors: each names the file, the key and its line -------------------------------------------


def err(tmp_path, text):
    p = write(tmp_path, text)
    with pytest.raises(SpecError) as info:
        load_spec(p)
    return str(info.value).replace(str(p), "F"), info.value


def test_syntax_error_has_line_and_column(tmp_path):
    msg, e = err(tmp_path, "[grid]\nshape = 7 9\n")
    assert msg.startswith("F: TOML syntax error") and "line 2" in msg and "column" in msg


def test_unknown_top_level_key(tmp_path):
    msg, e = err(tmp_path, "colour = 3\n" + GOOD)
    assert msg.startswith("F line 1 (colour): unknown key 'colour'")
    assert (e.key, e.line) == ("colour", 1)
    msg, e = err(tmp_path, GOOD + "colour = 3\n")  # this one lands in [hyper]
    assert msg.startswith("F line 20 (hyper.colour): unknown key 'colour'")


def test_unknown_grid_key(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("slip = 0.1", "slipp = 0.1"))
    assert msg.startswith("F line 4 (grid.slipp): unknown key 'slipp'; allowed here: absorbing, initial, obstacles, shape, slip")


def test_cell_outside_grid_names_the_element_and_its_line(tmp_path):
    text = GOOD.replace("\ng = [[0, 3]]", "\ng = [\n  [0, 3],\n  [5, 1],\n]")
    msg, e = err(tmp_path, text)
    assert msg == "F line 12 (labels.g[1]): cell [5, 1] lies outside the 3 x 4 grid"
    assert (e.key, e.line) == ("labels.g[1]", 12)


def test_label_on_obstacle(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("\ng = [[0, 3]]", "\ng = [[0, 3], [1, 1]]"))
    assert msg == "F line 10 (labels.g[1]): cell [1, 1] is an obstacle and cannot carry labels"


def test_duplicate_cell_and_bad_cell_type(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("obstacles = [[1, 1]]", "obstacles = [[1, 1], [1, 1]]"))
    assert msg == "F line 6 (grid.obstacles[1]): cell [1, 1] is listed twice"
    msg, _ = err(tmp_path, GOOD.replace("initial = [2, 0]", 'initial = "a1"'))
    assert msg == "F line 5 (grid.initial): must be a pair of integers [row, column], not 'a1'"
    msg, _ = err(tmp_path, GOOD.replace("shape = [3, 4]", "shape = [3, 0]"))
    assert msg.startswith("F line 3 (grid.shape): shape [3, 0]")


def test_unknown_label_in_formula(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace('task = "F g & G w"', 'task = "F g & G zz"'))
    assert msg.startswith("F line 14 (formulas.task): unknown label 'zz' in formula 'F g & G zz'")
    assert "known propositions: g, w, attack, anomaly" in msg


def test_unknown_label_in_ids_variant(tmp_path):
    text = GOOD.replace('ids = "F(anomaly & X anomaly)"', '[formulas.ids]\npaper = "F u"\nreference = "F anomaly"')
    msg, _ = err(tmp_path, text)
    assert msg.startswith("F line 16 (formulas.ids.paper): unknown label 'u'")


def test_unbalanced_formula_is_reported_where_written(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace('ids = "F(anomaly & X anomaly)"', 'ids = "F(anomaly & X anomaly"'))
    assert msg == "F line 15 (formulas.ids): column 2: '(' is never closed in 'F(anomaly & X anomaly'"
    msg, _ = err(tmp_path, GOOD.replace('task = "F g & G w"', 'task = "F g) & G[0..2 w"'))
    assert msg == "F line 14 (formulas.task): column 4: ')' closes nothing in 'F g) & G[0..2 w'"
    msg, _ = err(tmp_path, GOOD.replace('task = "F g & G w"', 'task = \'F "g & G w\''))
    assert msg == "F line 14 (formulas.task): column 3: the quote is never closed in 'F \"g & G w'"


def test_ids_table_needs_both_variants(tmp_path):
    text = GOOD.replace('ids = "F(anomaly & X anomaly)"', '[formulas.ids]\npaper = "F anomaly"')
    msg, _ = err(tmp_path, text)
    assert msg.startswith("F line 15 (formulas.ids): missing variant 'reference'")


def test_missing_formulas_and_task(tmp_path):
    msg, _ = err(tmp_path, "[grid]\nshape = [2, 2]\n")
    assert msg == "F: missing table [formulas]"
    msg, _ = err(tmp_path, "[grid]\nshape = [2, 2]\n[formulas]\nids = 'F attack'\n")
    assert msg == "F line 3 (formulas): missing key 'task' (phi_task)"


def test_reserved_and_malformed_label_names(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("\ng = [[0, 3]]", "\nattack = [[0, 3]]"))
    assert msg == "F line 10 (labels.attack): label name 'attack' is reserved"
    msg, _ = err(tmp_path, GOOD.replace("\ng = [[0, 3]]", "\nGoal = [[0, 3]]"))
    assert "label name 'Goal' must be a lower-case identifier" in msg


def test_label_except_table(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("w = { except = [[2, 0]] }", "w = { but = [[2, 0]] }"))
    assert msg.startswith("F line 11 (labels.w.but): unknown key 'but'")
    msg, _ = err(tmp_path, GOOD.replace("w = { except = [[2, 0]] }", "w = { except = [[2, 0], [9, 9]] }"))
    assert msg == "F line 11 (labels.w.except[1]): cell [9, 9] lies outside the 3 x 4 grid"


def test_label_on_no_cell(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("\ng = [[0, 3]]", "\ng = []"))
    assert msg == "F line 10 (labels.g): label 'g' is on no cell (a grid's propositions are the labels of its cells)"


def test_bad_hyperparameters(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("gamma = 0.95", "gamma = 1.5"))
    assert msg.startswith("F line 19 (hyper.gamma): hyperparameter gamma = 1.5 must lie in (0, 1)")
    msg, _ = err(tmp_path, GOOD.replace("episodes = 1000", "episodes = 1e3"))
    assert msg == "F line 18 (hyper.episodes): must be an integer, not a number"
    msg, _ = err(tmp_path, GOOD.replace("episodes = 1000", "epsiodes = 1000"))
    assert msg.startswith("F line 18 (hyper.epsiodes): unknown key")


def test_slip_and_obstacle_conflicts(tmp_path):
    msg, _ = err(tmp_path, GOOD.replace("slip = 0.1", "slip = 2"))
    assert msg == "F line 4 (grid.slip): slip 2.0 must lie in [0, 1]"
    msg, _ = err(tmp_path, GOOD.replace("absorbing = [[0, 3]]", "absorbing = [[1, 1]]"))
    assert msg == "F line 7 (grid.absorbing[0]): cell [1, 1] is also an obstacle"
    msg, _ = err(tmp_path, GOOD.replace("initial = [2, 0]", "initial = [1, 1]"))
    assert msg == "F line 5 (grid.initial): initial cell [1, 1] is an obstacle"


def test_not_utf8(tmp_path):
    p = tmp_path / "bin.toml"
    p.write_bytes(b"\xff\xfe[grid]")
    with pytest.raises(SpecError, match=r"bin.toml: not UTF-8"):
        load_spec(p)


def test_key_lines_scanner():
    text = (
        '# [not] a = header\n'
        'title = "x = [y]"  # comment [z]\n'
        '[a . "b c"]\n'
        'k = [\n'
        '  [1, 2],  # [c]\n'
        '  { p = """multi\n'
        'line = [x]""", q = 2 },\n'
        ']\n'
        "'lit' = 'v'\n"
    )
    lines = key_lines(text)
    assert lines["title"] == 2 and lines["a.b c"] == 3 and lines["a.b c.k"] == 4
    assert lines["a.b c.k[0]"] == 5 and lines["a.b c.k[0][1]"] == 5
    assert lines["a.b c.k[1].p"] == 6 and lines["a.b c.k[1].q"] == 7 and lines["a.b c.lit"] == 9
    assert "line" not in lines and lines["a"] == 3  # an implicit table starts at its first header


# -- any world survives a round trip ------------------------------------------------------------


@st.composite
def cases(draw):
    rows, cols = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    obstacles = set(draw(st.lists(st.sampled_from(cells), max_size=len(cells) - 1, unique=True)))
    free = [c for c in cells if c not in obstacles]
    absorbing = set(draw(st.lists(st.sampled_from(free), max_size=3, unique=True)))
    names = draw(st.lists(st.sampled_from(["a", "goal", "x_1", "d"]), max_size=3, unique=True))
    labels: dict = {}
    for n in names:
        for c in draw(st.lists(st.sampled_from(free), max_size=len(free), unique=True)):
            labels.setdefault(c, set()).add(n)
    world = GridWorld((rows, cols), labels=labels, obstacles=obstacles, absorbing=absorbing,
                      slip=draw(st.floats(0, 1)), initial=draw(st.sampled_from(free)))
    atoms = " & ".join(f"F {n}" for n in world.label_names) or "true"
    ids = draw(st.sampled_from([{}, {"paper": "F attack", "reference": "F attack"},
                                {"paper": "F anomaly", "reference": 'G "attack"'}]))
    hyper = Hyperparameters(gamma=draw(st.floats(0.5, 0.9999)), episodes=draw(st.integers(1, 2**20)))
    return CaseStudy(draw(st.sampled_from(["g", "my grid", 'q"uote'])), world, atoms, ids, hyper,
                     draw(st.sampled_from(["", "line one\nline two", "tab\there"])))


@given(cases())
def test_round_trip_of_generated_specs(case):
    assert loads_spec(dumps_spec(case)) == case


_keys = st.text("abcxyz_-", min_size=1, max_size=4) | st.sampled_from(["a b", "q.d", 'x"y', "[z]", "#"])
_scalars = st.integers(-5, 5) | st.booleans() | st.text("ab =[]{}#\"'\n\\", max_size=6)
_values = st.recursive(_scalars, lambda inner: st.lists(inner, max_size=3)
                       | st.dictionaries(_keys, inner, min_size=1, max_size=3), max_leaves=8)


def _paths(obj, prefix):
    if isinstance(obj, dict):
        for k, v in obj.items():
            p = f"{prefix}.{k}" if prefix else k
            yield p, k
            yield from _paths(v, p)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, f"{prefix}[{i}]")


@given(st.dictionaries(_keys, _values, min_size=1, max_size=4), st.booleans())
def test_key_lines_finds_every_key(doc, multiline):
    import tomli_w

    text = tomli_w.dumps(doc, multiline_strings=multiline)
    lines = key_lines(text)
    src = text.split("\n")
    for path, key in _paths(doc, ""):
        assert path in lines, (path, text)
        bare = key.replace("-", "").replace("_", "").isalnum()
        if bare:  # the key's line names the key
            assert key in src[lines[path] - 1], (path, lines[path], text)
