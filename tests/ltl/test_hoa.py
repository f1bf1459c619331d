"""HOA v1: our output reads back to the same automaton; Spot's output reads in."""
import pytest

from labkit.errors import AutomatonError
from labkit.ltl import all_words, from_hoa, to_dfa, to_hoa

SPOT_AUB = """HOA: v1
name: "a U b"
States: 2
Start: 1
AP: 2 "a" "b"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc deterministic
properties: stutter-invariant terminal
--BODY--
State: 0 {0}
[t] 0
State: 1
[1] 0
[0&!1] 1
--END--
"""


@pytest.mark.parametrize("formula, exclusive", [
    ("E(meat@heat & salad@pers & X E meat@pers)", None),
    ("E p0 & E p1 & E p2", [["p0", "p1", "p2"]]),
    ('a U (X "b c" | F d)', None),
])
def test_round_trip(formula, exclusive):
    dfa = to_dfa(formula, exclusive=exclusive)
    back = from_hoa(to_hoa(dfa))
    assert (back.ap, back.n_states, back.n_edges, back.initial, back.accepting, back.exclusive) == (
        dfa.ap, dfa.n_states, dfa.n_edges, dfa.initial, dfa.accepting, dfa.exclusive)
    assert back.edges == dfa.edges and back.formula == dfa.formula


def test_reads_spots_incomplete_output_and_adds_the_sink():
    dfa = from_hoa(SPOT_AUB)
    ref = to_dfa("a U b")
    assert dfa.n_states == 3 and dfa.initial == 1 and dfa.is_sink(2)
    for word in all_words(["a", "b"], 4):
        assert dfa.accepts(word) == ref.accepts(word)


@pytest.mark.parametrize("text, message", [
    ("HOA: v2\n", "line 1: unsupported HOA version v2"),
    ("States: 1\n", "line 1: a HOA automaton starts with"),
    ("HOA: v1\nStart: 0\nAcceptance: 1 Inf(0)\n--BODY--\n--END--", "missing 'States:'"),
    (SPOT_AUB.replace("Acceptance: 1 Inf(0)", "Acceptance: 2 Inf(0)&Inf(1)"), "line 7: unsupported acceptance"),
    (SPOT_AUB.replace("[1] 0", "[1] 0 {0}"), "line 14: edge 1 -> 0: transition-based acceptance"),
    (SPOT_AUB.replace("[1] 0", "[5] 0"), "line 14: AP number 5 is out of range"),
    (SPOT_AUB.replace("[1] 0", "[1 & ] 0"), "line 14: expected a label expression"),
    (SPOT_AUB.replace("[0&!1] 1", "[0] 1"), "state 1 is not deterministic"),
    (SPOT_AUB.replace("[1] 0", "[1] 7"), "line 14: edge 1 -> 7: state 7 is out of range"),
    (SPOT_AUB.replace("--END--", ""), "expected 'State:' or --END--"),
    (SPOT_AUB.replace("State: 0 {0}", "State: 0 {0} %"), "line 11: unexpected character '%'"),
])
def test_malformed_input_names_line_and_problem(text, message):
    with pytest.raises(AutomatonError, match=message):
        from_hoa(text)


def test_round_trip_keeps_the_capacity():
    dfa = to_dfa("F(a@t & b@t & c@t) | F(d & X a@t)", exclusive=[["a@t", "d"]],
                 capacity=[(["a@t", "b@t", "c@t"], 2)])
    text = to_hoa(dfa)
    assert "labkit-capacity: 2 0 1 2" in text
    back = from_hoa(text)
    assert (back.n_states, back.edges, back.exclusive, back.capacity) == (
        dfa.n_states, dfa.edges, dfa.exclusive, dfa.capacity)


def test_buchi_acceptance_reads_the_dfa_right_because_acceptance_is_never_left():
    """HOA says Büchi (Inf(0)): an infinite word whose run visits the accepting state
    infinitely often. For the finite-word DFA of a co-safe formula that is the same thing as
    a prefix accepted, because the accepting state loops on every letter and has no way out."""
    import random

    from labkit.ltl import random_formula

    rng = random.Random(7)
    closed = 0
    for _ in range(200):
        dfa = to_dfa(random_formula(rng, aps=("a", "b", "c"), size=6, cosafe=True))
        for s in dfa.accepting:
            assert dfa.successors[s] == (s,) and str(dfa.edges[(s, s)]) == "true"
            closed += 1
        assert "acc-name: Buchi" in to_hoa(dfa)
    assert closed >= 150   # most random co-safe formulas are satisfiable
