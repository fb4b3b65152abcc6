"""PRISM-games import through stormpy: structure of small hand-written files, and rejections."""

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from secplan.models.game import Owner

pytestmark = pytest.mark.requires_stormpy
DATA = Path(__file__).resolve().parent / "data"


def load(name, **kw):
    from secplan.models.prism import load_prism

    return load_prism(DATA / name, **kw)


def by_value(game):
    """PRISM variable value s -> game state (Storm's numbering is not fixed by the file)."""
    return {int(re.search(r"s=(\d+)", n).group(1)): k for k, n in enumerate(game.state_names)}


def choices(game, state):
    """action name -> {successor: probability} of a state."""
    out = {}
    for r in game.choices(state):
        out[game.action_names[int(game.action[r])]] = {
            int(game.successor[e]): float(game.probability[e]) for e in game.entries(r)
        }
    return out


def test_two_player_structure():
    pg = load("two_players.smg")
    g = pg.game
    st = by_value(g)
    assert pg.model_type == "smg" and pg.players == ("robot", "intruder") and pg.controller == "robot"
    assert g.player_names == ("robot", "intruder", "nature")
    assert g.num_states == 5 and g.num_choices == 8 and g.num_entries == 10
    assert g.initial.tolist() == [st[0]]
    owners = {v: Owner(int(g.owner[st[v]])) for v in range(5)}
    assert owners == {0: Owner.CONTROLLER, 1: Owner.ATTACKER, 2: Owner.CONTROLLER, 3: Owner.CONTROLLER,
                      4: Owner.NATURE}  # 4 has no command: Storm closes it with a self-loop, no player
    assert choices(g, st[0]) == {"north": {st[1]: 0.25, st[2]: 0.75}, "south": {st[3]: 1.0}, "wait": {st[0]: 1.0}}
    assert choices(g, st[1]) == {"block": {st[3]: 1.0}, "pass": {st[2]: 0.5, st[4]: 0.5}}
    assert choices(g, st[2]) == {"wait": {st[2]: 1.0}}
    assert choices(g, st[4]) == {"tau": {st[4]: 1.0}}
    # state labels (without Storm's init/deadlock) are the letter of every entry leaving the state
    assert g.ap == ("goal", "trap", "seen")
    want = {0: set(), 1: {"seen"}, 2: {"goal", "seen"}, 3: {"trap"}, 4: set()}
    for v, s in st.items():
        for r in g.choices(s):
            for e in g.entries(r):
                assert g.letter_of(e) == want[v]


def test_other_controller():
    g = load("two_players.smg", controller="intruder").game
    st = by_value(g)
    assert g.player_names == ("intruder", "robot", "nature")
    assert [int(g.owner[st[v]]) for v in range(5)] == [Owner.ATTACKER, Owner.CONTROLLER, Owner.ATTACKER,
                                                       Owner.ATTACKER, Owner.NATURE]


def test_unknown_controller():
    from secplan.models.prism import PrismError

    with pytest.raises(PrismError, match=r"two_players.smg: no player named 'nobody'; the players are robot, intruder"):
        load("two_players.smg", controller="nobody")


def test_third_player_is_rejected():
    from secplan.models.prism import PrismError

    with pytest.raises(PrismError, match=r"three_players.smg: declares 3 players \(a, b, c\)"):
        load("three_players.smg")


def test_concurrent_game_is_rejected():
    from secplan.models.prism import PrismError

    with pytest.raises(PrismError, match=r"concurrent.prism: concurrent stochastic games \(csg\) are not supported"):
        load("concurrent.prism")


def test_ctmc_is_rejected():
    from secplan.models.prism import PrismError

    with pytest.raises(PrismError, match=r"rates.prism: model type 'ctmc'; secplan imports smg"):
        load("rates.prism")


def test_syntax_error_names_file_and_line():
    from secplan.models.prism import PrismError

    with pytest.raises(PrismError, match=r"broken.smg: Storm could not parse the file: .*Parsing error at 6:1"):
        load("broken.smg")


def test_mdp_with_constants_is_a_one_player_game():
    from secplan.models.prism import PrismError

    with pytest.raises(PrismError, match="coin.prism: undefined constants N"):
        load("coin.prism")
    pg = load("coin.prism", constants="N=2")
    g = pg.game
    assert pg.model_type == "mdp" and pg.players == () and pg.controller is None
    assert g.num_states == 3 and np.all(g.owner == Owner.CONTROLLER)
    x = {int(re.search(r"x=(\d+)", n).group(1)): k for k, n in enumerate(g.state_names)}
    assert choices(g, x[1]) == {"toss": {x[2]: 0.5, x[0]: 0.5}, "stop": {x[2]: 1.0}}
    assert g.letter_of(g.entry_start[g.row_start[x[2]]]) == {"done"}


def test_dtmc_is_a_nature_only_game():
    g = load("chain.prism").game
    assert np.all(g.owner == Owner.NATURE) and g.num_choices == 2
    assert sorted(g.probability.tolist()) == [0.3, 0.7, 1.0]


def test_missing_file():
    with pytest.raises(OSError):
        load("nope.smg")


def test_many_labels(tmp_path):
    """More labels than fit in one 62-bit mask: every state still gets exactly its labels."""
    labels = "\n".join(f'label "l{k}" = x={k % 5};' for k in range(70))
    p = tmp_path / "many.prism"
    p.write_text(f"dtmc\nmodule m\n  x : [0..4] init 0;\n  [] true -> 0.5:(x'=mod(x+1,5)) + 0.5:(x'=x);\n"
                 f"endmodule\n{labels}\n")
    from secplan.models.prism import load_prism

    g = load_prism(p).game
    assert len(g.ap) == 70 and len(g.letters) == 5
    for s in range(g.num_states):
        x = int(re.search(r"x=(\d)", g.state_names[s]).group(1))
        for e in g.entries(int(g.row_start[s])):
            assert g.letter_of(e) == {f"l{k}" for k in range(70) if k % 5 == x}


# -- random turn-based games written as PRISM text, imported back ---------------------------------



@st.composite
def smg_texts(draw):
    n = draw(st.integers(2, 6))
    owner = [0, 1] + draw(st.lists(st.integers(0, 1), min_size=n - 2, max_size=n - 2))
    moves = {}  # (state, action) -> {successor: eighths}
    for s in range(n):
        for k in range(draw(st.integers(1, 3))):
            succ = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3, unique=True))
            cuts = sorted(draw(st.lists(st.integers(1, 7), min_size=len(succ) - 1, max_size=len(succ) - 1, unique=True)))
            parts = [b - a for a, b in zip([0] + cuts, cuts + [8])]
            moves[(s, f"a{s}_{k}")] = dict(zip(succ, parts))
    labels = {f"l{j}": draw(st.sets(st.integers(0, n - 1))) for j in range(2)}
    lines = ["smg"]
    for p in (0, 1):
        acts = ", ".join(f"[{a}]" for (s, a) in moves if owner[s] == p)
        lines += [f"player p{p}", f"  {acts}", "endplayer"]
    lines += ["module m", f"  s : [0..{n - 1}] init 0;"]
    for (s, a), dist in moves.items():
        rhs = " + ".join(f"{q}/8:(s'={t})" for t, q in dist.items())
        lines.append(f"  [{a}] s={s} -> {rhs};")
    lines.append("endmodule")
    for name, states in labels.items():
        lines.append(f'label "{name}" = ' + (" | ".join(f"s={x}" for x in sorted(states)) or "false") + ";")
    return "\n".join(lines) + "\n", n, owner, moves, labels


@settings(max_examples=40)
@given(smg_texts(), st.booleans())
def test_random_smg_round_trip(tmp_path_factory, case, swap):
    from secplan.models.prism import load_prism

    text, n, owner, moves, labels = case
    p = tmp_path_factory.mktemp("smg") / "g.smg"
    p.write_text(text)
    g = load_prism(p, controller="p1" if swap else None).game
    st_ = by_value(g)
    reached = set(st_)  # Storm builds the reachable part only
    assert 0 in reached and g.initial.tolist() == [st_[0]]
    ctrl = 1 if swap else 0
    for v in reached:
        s = st_[v]
        assert int(g.owner[s]) == (Owner.CONTROLLER if owner[v] == ctrl else Owner.ATTACKER)
        want = {a: {st_[t]: q / 8 for t, q in d.items()} for (x, a), d in moves.items() if x == v}
        assert choices(g, s) == want
        for r in g.choices(s):
            for e in g.entries(r):
                assert g.letter_of(e) == {name for name, xs in labels.items() if v in xs}


def same_game(a, b):
    fields = ("owner", "row_start", "action", "entry_start", "successor", "probability", "letter", "initial")
    return (all(np.array_equal(getattr(a, f), getattr(b, f)) for f in fields)
            and (a.letters, a.ap, a.action_names, a.player_names, a.state_names)
            == (b.letters, b.ap, b.action_names, b.player_names, b.state_names))


def test_max_states_refuses_a_larger_model_with_its_size():
    """two_players.smg has 5 states (s : [0..4]): a limit of 4 builds it in the size probe and
    refuses it with the exact count; a limit of 5 loads the same game as no limit."""
    from secplan.models.prism import ModelTooLarge, PrismError

    with pytest.raises(ModelTooLarge, match=r"two_players.smg: the model has 5 states, more than the limit of 4 "
                                            r"states \(--max-states\); raise it with --max-states 5 ") as err:
        load("two_players.smg", max_states=4)
    assert isinstance(err.value, PrismError)
    assert same_game(load("two_players.smg", max_states=5).game, load("two_players.smg").game)


def test_max_states_below_the_variable_ranges_probes_and_loads_the_same_game(tmp_path):
    """The variables allow 10^6 states, 4 are reachable: a limit of 100 sends the build through
    the size probe (a child process), which lets it pass; the game is the one built without it."""
    p = tmp_path / "sparse.prism"
    p.write_text("mdp\nmodule m\n  x : [0..999999] init 0;\n  [go] x<3 -> 0.5:(x'=x+1) + 0.5:(x'=x);\n"
                 "  [stay] x>=3 -> true;\nendmodule\nlabel \"end\" = x=3;\n")
    from secplan.models.prism import load_prism

    limited = load_prism(p, max_states=100).game
    assert limited.num_states == 4 and same_game(limited, load_prism(p).game)


def test_max_states_with_an_unbounded_variable(tmp_path):
    """``x : int`` has no range (its bound is Storm's uninitialised expression, which must not be
    evaluated): the size probe counts the 5 reachable states (x = 0..3, then b set)."""
    from secplan.models.prism import ModelTooLarge, load_prism

    p = tmp_path / "unbounded.prism"
    p.write_text("mdp\nmodule m\n  x : int init 0;\n  b : bool init false;\n  [go] x<3 -> (x'=x+1);\n"
                 "  [stop] x>=3 -> (b'=true);\nendmodule\n")
    with pytest.raises(ModelTooLarge, match="unbounded.prism: the model has 5 states, more than the limit of 4 states"):
        load_prism(p, max_states=4)
    assert load_prism(p, max_states=5).game.num_states == 5


def test_max_states_probe_reports_storms_build_error_like_the_build(tmp_path):
    """An assignment out of its variable's range fails Storm's build; the size probe's child
    reports the same error as the build without a limit."""
    from secplan.models.prism import ModelTooLarge, PrismError, load_prism

    p = tmp_path / "outside.prism"
    p.write_text("mdp\nmodule m\n  x : [0..999999] init 0;\n  [go] x<3 -> (x'=x+1);\n  [back] x=3 -> (x'=x-5);\nendmodule\n")
    with pytest.raises(PrismError, match="outside.prism: Storm could not build the model: ") as unlimited:
        load_prism(p)
    with pytest.raises(PrismError) as limited:
        load_prism(p, max_states=100)
    assert str(limited.value) == str(unlimited.value) and not isinstance(limited.value, ModelTooLarge)
