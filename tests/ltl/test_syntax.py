"""Parser and printers: Spot's precedence, aliases, round trip, positioned errors (fuzzed)."""
import pickle

import random

import pytest
from hypothesis import given, settings, strategies as st

from labkit.errors import LTLSyntaxError
from labkit.ltl import (
    And, Finally, Globally, Implies, Next, Not, Or, Prop, Until, parse, random_formula, to_latex,
    to_spot,
)

a, b, c = Prop("a"), Prop("b"), Prop("c")


@pytest.mark.parametrize("text, tree", [
    ("a & b | c", Or((And((a, b)), c))),
    ("a | b & c", Or((a, And((b, c))))),
    ("a -> b -> c", Implies(a, Implies(b, c))),
    ("a U b U c", Until(a, Until(b, c))),
    ("a & b U c", And((a, Until(b, c)))),
    ("F a U b", Until(Finally(a), b)),
    ("!a U b", Until(Not(a), b)),
    ("X F a", Next(Finally(a))),
    ("XF a", Next(Finally(a))),
    ("GF(a)", Globally(Finally(a))),
    ("GFa", Globally(Finally(a))),
    ("XEb & Fc", And((Next(Finally(b)), Finally(c)))),
    ('"Fa" & Fab & F1', And((Prop("Fa"), Finally(Prop("ab")), Prop("F1")))),
    ("E a", Finally(a)),
    ("◇ a ∧ □ ¬ b", And((Finally(a), Globally(Not(b))))),
    ("○ a → b", Implies(Next(a), b)),
    ("<> a && [] b || () c", Or((And((Finally(a), Globally(b))), Next(c)))),
    ("a & (b & c)", And((a, And((b, c))))),
    ("1 | 0", Or((parse("true"), parse("false")))),
])
def test_precedence_and_aliases(text, tree):
    assert parse(text) == tree


def test_propositions():
    f = parse('E(meat@heat & "salad pers" & X E meat@pers) & p_1 & "F"')
    assert f.aps == {"meat@heat", "salad pers", "meat@pers", "p_1", "F"}
    assert str(f) == 'F(meat@heat & "salad pers" & X F meat@pers) & p_1 & "F"'
    assert to_spot(parse("meat@heat")) == '"meat@heat"'


def test_formulas_are_values():
    f = parse("F(a & X F b)")
    assert f == parse("F (a&X F b)") and hash(f) == hash(parse("E(a & XE b)"))
    assert pickle.loads(pickle.dumps(f)) == f
    assert sorted([parse("b"), parse("a"), f, parse("true")])[0] == parse("true")
    with pytest.raises(Exception):
        f.arg = a


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32).map(random.Random), st.integers(0, 12))
def test_round_trip(rng, size):
    f = random_formula(rng, aps=("a", "b", "meat@heat", "x y", "U", "Fa", "Gmeat@x", "F1"), size=size)
    assert parse(str(f)) == f
    assert parse(to_spot(f)) == f


def test_latex():
    assert to_latex(parse("E(meat@heat & X E b1)")) == (
        r"\mathcal{E} ((\mathrm{meat}, \mathrm{heat}) \wedge \mathcal{X} \mathcal{E} b_{1})")
    assert to_latex(parse("!(a | b) U c")) == r"\neg (a \vee b) \,\mathcal{U}\, c"


@pytest.mark.parametrize("text, pos, reason", [
    ("", 0, "expected a formula"),
    ("a &", 3, "expected a proposition"),
    ("(a | b", 6, "')' to close the '(' at position 0"),
    ("a b", 2, "expected an operator"),
    ("a $ b", 2, "unexpected character '$'"),
    ('"abc', 0, "unterminated quoted proposition"),
    ("meat@", 5, "expected a location label"),
    ("F)", 1, "expected a proposition"),
])
def test_errors_name_the_position(text, pos, reason):
    with pytest.raises(LTLSyntaxError) as e:
        parse(text)
    assert e.value.pos == pos and reason in str(e.value)
    if text:
        lines = str(e.value).splitlines()
        assert lines[-2] == "  " + text and lines[-1] == "  " + " " * pos + "^"


@settings(max_examples=400, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("ab@\"()!&|-><XFGEURWM ~^◇□○¬∧∨→↔01tx\\[]")), max_size=30) | st.text(max_size=20))
def test_fuzz_only_syntax_errors_escape(text):
    try:
        f = parse(text)
    except LTLSyntaxError as e:
        assert 0 <= e.pos <= len(text) and "^" in str(e) or not text.strip()
    else:
        assert parse(str(f)) == f


def test_deep_nesting_is_a_syntax_error():
    with pytest.raises(LTLSyntaxError, match="nested too deeply"):
        parse("(" * 5000 + "a" + ")" * 5000)


def test_constructors_check_their_operands():
    for bad in (lambda: Not("a"), lambda: Until(a, 3), lambda: And((a,)), lambda: Or((a, "b")),
                lambda: Prop(""), lambda: parse("true").__class__("yes")):
        with pytest.raises((TypeError, ValueError)):
            bad()


@pytest.mark.parametrize("text, tree", [
    ("F cup-1@heat", Finally(Prop("cup-1@heat"))),
    ("cup-1@heat->b", Implies(Prop("cup-1@heat"), Prop("b"))),
    ("a->b@c", Implies(Prop("a"), Prop("b@c"))),            # a dash before > is still an arrow
    ("a-->b@c", Implies(Prop("a"), Prop("b@c"))),
    ("Ecup-1@heat", Finally(Prop("cup-1@heat"))),
    ('F "Fork@heat"', Finally(Prop("Fork@heat"))),
])
def test_a_dash_inside_an_object_name(text, tree):
    """Scene object names may hold '-' (cup-1): the object of object@label may too."""
    f = parse(text)
    assert f == tree and parse(str(f)) == f
    assert str(Prop("cup-1@heat")) == "cup-1@heat" and str(Prop("cup-1")) == '"cup-1"'


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32).map(random.Random), st.integers(0, 10))
def test_round_trip_with_dashed_object_names(rng, size):
    f = random_formula(rng, aps=("a", "cup-1@heat", "x--y@z", "F-1@l", "Fork-2@l"), size=size)
    assert parse(str(f)) == f and parse(to_spot(f)) == f
