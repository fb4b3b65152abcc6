"""HOA v1 export/import (verify/automata/hoa.py): hand-checked automata, errors, and Spot agreement."""

import pytest

from secplan.verify.automata.dra import DRA, Edge, fin_bit, inf_bit
from secplan.verify.automata.hoa import HoaError, from_hoa, load_hoa, save_hoa, to_hoa

GFP = DRA(ap=("p",), initial=0, num_pairs=1, edges=((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))


def _hoa(acc: str, body: str, ap: str = '1 "p"', extra: str = "") -> str:
    return f"HOA: v1\nStates: 2\nStart: 0\nAP: {ap}\n{extra}Acceptance: {acc}\n--BODY--\n{body}\n--END--\n"


def test_round_trip_keeps_every_transition():
    b = from_hoa(to_hoa(GFP))
    assert b.num_states == 1 and b.num_pairs == 1
    assert b.step(0, {"p"}) == (0, inf_bit(0)) and b.step(0, set()) == (0, 0)


def test_state_based_buchi_becomes_one_pair_on_outgoing_edges():
    a = from_hoa(_hoa("1 Inf(0)", "State: 0 {0}\n[0] 1\n[!0] 0\nState: 1\n[t] 0"))
    assert a.num_pairs == 1
    # Inf(0): C empty, B = edges leaving state 0
    assert a.step(0, {"p"}) == (1, inf_bit(0)) and a.step(0, set()) == (0, inf_bit(0))
    assert a.step(1, {"p"}) == (0, 0)


def test_streett_one_pair_gives_two_rabin_pairs():
    a = from_hoa(_hoa("2 Fin(0) | Inf(1)", "State: 0\n[0] 0 {0}\n[!0] 1 {1}\nState: 1\n[t] 0"))
    assert a.num_pairs == 2
    # pair 0 = (C={0}, B=all), pair 1 = (C=none, B={1})
    assert a.step(0, {"p"}) == (0, fin_bit(0) | inf_bit(0))
    assert a.step(0, set()) == (1, inf_bit(0) | inf_bit(1))


def test_negated_sets_and_true_false_acceptance():
    a = from_hoa(_hoa("1 Inf(!0)", "State: 0\n[0] 0 {0}\n[!0] 1\nState: 1\n[t] 0 {0}"))
    assert a.step(0, {"p"}) == (0, 0) and a.step(0, set()) == (1, inf_bit(0))
    assert from_hoa(_hoa("0 t", "State: 0\n[t] 1\nState: 1\n[t] 0")).num_pairs == 1
    assert from_hoa(_hoa("0 f", "State: 0\n[t] 1\nState: 1\n[t] 0")).num_pairs == 0


def test_incomplete_automaton_gets_a_rejecting_sink():
    a = from_hoa(_hoa("2 Fin(0) & Inf(1)", "State: 0\n[0] 1 {1}\nState: 1\n[0] 0"))
    a.check()
    assert a.num_states == 3
    assert a.step(0, set()) == (2, 0)
    assert a.step(2, {"p"}) == (2, fin_bit(0))


def test_implicit_labels_and_aliases():
    # implicit labels: edge i is letter i with AP 0 as the least significant bit
    a = from_hoa(_hoa("1 Inf(0)", "State: 0\n0\n1 {0}\n1\n0\nState: 1\n1\n1\n1\n1", ap='2 "a" "b"'))
    assert a.step(0, set())[0] == 0 and a.step(0, {"a"}) == (1, inf_bit(0))
    assert a.step(0, {"b"})[0] == 1 and a.step(0, {"a", "b"})[0] == 0
    b = from_hoa(_hoa("1 Inf(0)", "State: 0\n[@x] 1\n[!@x] 0\nState: 1\n[t] 1 {0}", ap='2 "a" "b"',
                      extra="Alias: @x 0 & !1\n"))
    assert b.step(0, {"a"})[0] == 1 and b.step(0, {"a", "b"})[0] == 0


@pytest.mark.parametrize(
    "text, message",
    [
        (_hoa("1 Inf(0)", "State: 0\n[0] 1\n[t] 0\nState: 1\n[t] 1"), "not deterministic"),
        (_hoa("1 Inf(0)", "State: 0\n[t] 0&1\nState: 1\n[t] 1"), "alternation"),
        (_hoa("2 Inf(0) & Inf(1)", "State: 0\n[t] 0 {0 1}\nState: 1\n[t] 1"), "generalized Rabin"),
        (_hoa("1 Inf(0)", "State: 0\n[t] 0\nState: 1\n[t] 1", extra="Start: 1\n"), "initial states"),
        (_hoa("1 Inf(3)", "State: 0\n[t] 0\nState: 1\n[t] 1"), "out of range"),
        (_hoa("1 Inf(0)", "State: 0\n[2] 0\nState: 1\n[t] 1"), "atomic proposition 2"),
        ("HOA: v1\nStates: 1\n", "end of input"),
        ("States: 1", "HOA: v1"),
    ],
)
def test_bad_input_is_rejected_with_a_clear_message(text, message):
    with pytest.raises(HoaError, match=message):
        from_hoa(text)


def test_save_and_load(tmp_path):
    p = tmp_path / "a.hoa"
    save_hoa(GFP, p)
    assert load_hoa(p).step(0, {"p"}) == (0, inf_bit(0))
    p.write_text("HOA: v1\nbogus", encoding="utf-8")
    with pytest.raises(HoaError, match="a.hoa"):
        load_hoa(p)


@pytest.mark.requires_spot
@pytest.mark.parametrize("formula", ["GF a | FG b", "(GF a & FG b) | (GF c & FG !a)", "G(a -> X(b U c))",
                                     "F(b & F(c & F(d & F e))) & G !a", "GF b & GF c & FG d"])
@pytest.mark.parametrize("acc", ["parity min odd", "parity max even", "generic", "colored parity min even"])
def test_spot_automata_import_and_export_equivalently(formula, acc):
    import spot

    opts = acc.split()
    aut = spot.translate(formula, *([" ".join(opts[1:]), opts[0]] if opts[0] == "colored" else [acc]), "deterministic")
    try:
        dra = from_hoa(aut.to_str("hoa"))
    except HoaError as exc:
        assert "generalized Rabin" in str(exc)
        assert not spot.to_generalized_rabin(aut).acc().is_rabin_like()[0]
        return
    dra.check()
    back = spot.automaton(to_hoa(dra))
    assert spot.is_deterministic(back) and spot.is_complete(back)
    assert spot.are_equivalent(back, spot.formula(formula))


_FULL = 'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "p"\nAcceptance: 1 Inf(0)\n--BODY--\nState: 0\n[0] 0 {0}\n[!0] 0\n--END--\n'


@pytest.mark.parametrize("cut", range(1, _FULL.count("\n")))
def test_truncated_text_is_a_hoa_error_naming_the_line(cut):
    """Every prefix that stops at a line end (the text cut off, e.g. a partial download) is
    rejected as malformed, with the line where the input ends, never with an AssertionError."""
    lines = _FULL.splitlines(keepends=True)
    text = "".join(lines[:cut])
    with pytest.raises(HoaError, match=rf"HOA line {cut}: unexpected end of input"):
        from_hoa(text)
