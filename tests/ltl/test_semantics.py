"""holds: each operator by hand, dualities, NNF, co-safety, progression's identity."""
import random

import pytest
from hypothesis import given, settings, strategies as st

from labkit.errors import NotCoSafeError
from labkit.ltl import (
    all_words, check_cosafe, difference, holds, is_cosafe, nnf, parse, progress, progress_word,
    random_formula,
)

A0, A1 = {"a0", "a1"}, {"a0"}
SIGMA = [A0, A1] * 3          # the paper's sigma = A0 A1 A0 A1 ...


@pytest.mark.parametrize("formula, expected", [
    ("a0", True), ("!a2", True), ("a0 & a1", True), ("X a1", False), ("X X a1", True),
    ("G a0", True), ("F a2", False), ("G(a1 -> X !a1)", True), ("a1 U !a1", True),
    ("!a1 U a1", True), ("a2 U a0", True), ("G F a1", False), ("F G a1", False), ("F G !a1", True),
    ("F(a0 & X F a1)", True), ("a2 R a0", True), ("a1 R a2", False), ("a2 W a2", False),
    ("a0 W a2", True), ("a1 M a0", True), ("a2 M a0", False), ("a0 xor a1", False),
    ("a0 <-> a1", True), ("true", True), ("false", False),
])
def test_operators_on_the_papers_word(formula, expected):
    assert holds(parse(formula), SIGMA) is expected


def test_strong_next_and_the_empty_word():
    assert not holds("X true", [{"a"}]) and holds("X true", [{"a"}, set()])
    assert holds("!X a", [{"a"}])             # a negated next is weak
    assert not any(holds(f, []) for f in ("true", "!a", "G a", "F a"))
    assert holds("G a", [{"a"}] * 3) and not holds("G a", [{"a"}, set()])


def test_letters_may_be_any_iterable_or_a_single_name():
    assert holds("a & X b", [["a"], "b"]) and holds("a", [("a", "c")])


FAMILIES = [("a U b", "!(!a R !b)"), ("a W b", "a U b | G a"), ("a M b", "b U (a & b)"),
            ("F a", "true U a"), ("G a", "false R a"), ("a -> b", "!a | b")]


@pytest.mark.parametrize("f, g", FAMILIES)
def test_dualities(f, g):
    assert difference(f, g, max_len=4) is None


def test_difference_finds_a_word():
    w = difference("F a", "X F a")
    assert w is not None and holds("F a", w) != holds("X F a", w)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32).map(random.Random), st.integers(0, 7))
def test_nnf_is_equivalent_and_negation_normal(rng, size):
    f = random_formula(rng, aps=("a", "b"), size=size)
    g = nnf(f)
    assert difference(f, g, max_len=3) is None
    for sub in g.subformulas():
        if type(sub).__name__ == "Not":
            assert type(sub.arg).__name__ in ("Prop", "Next")


@pytest.mark.parametrize("formula, cosafe", [
    ("F(a & X F b)", True), ("a U (b M c)", True), ("!(a & !b) | X c", True),
    ("a -> F b", True), ("!G a", True), ("!(a R b)", True),
    ("G a", False), ("!F a", False), ("a W b", False), ("!(a U b)", False), ("!X a", False),
])
def test_cosafe_fragment(formula, cosafe):
    assert is_cosafe(parse(formula)) is cosafe


def test_refusal_names_the_subformula():
    with pytest.raises(NotCoSafeError, match=r"contains G !b; G asks"):
        check_cosafe(parse("F a & !F b"))
    with pytest.raises(NotCoSafeError, match=r"!X a.*weak next"):
        check_cosafe(parse("F b | !X a"))


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**32).map(random.Random), st.integers(0, 7))
def test_progression_identity(rng, size):
    """A·u satisfies f exactly when u satisfies progress(f, A), for nonempty u."""
    f = random_formula(rng, aps=("a", "b"), size=size)
    for word in all_words(("a", "b"), 3):
        if len(word) >= 2:
            assert holds(f, word) == holds(progress(f, word[0]), word[1:])
            assert holds(f, word) == holds(progress_word(f, word[:-1]), word[-1:])


def test_progression_by_hand_on_phi1():
    phi1 = parse("F(pmh & psp & X F pmp)")
    assert progress(phi1, set()) == phi1
    assert str(progress(phi1, {"pmh", "psp"})) == "F pmp | F(pmh & psp & X F pmp)"
    assert str(progress_word(phi1, [{"pmh", "psp"}, {"pmp"}])) == "true"


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32).map(random.Random), st.integers(0, 10))
def test_random_cosafe_formulas_are_cosafe(rng, size):
    assert is_cosafe(random_formula(rng, aps=("a", "b"), size=size, cosafe=True))


def test_all_words_counts_and_order():
    words = list(all_words(["a", "b"], 3))
    assert len(words) == 1 + 4 + 16 + 64 and words[0] == () and len(set(words)) == len(words)
    assert [len(w) for w in words] == sorted(len(w) for w in words)
