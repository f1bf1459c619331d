"""Words and formulas to test with: every short word, random formulas, a difference finder.

The course grades a formula written for an English task statement by *semantic*
equivalence with a reference: two formulas are taken as equal when they agree on
every word up to a length (:func:`difference` finds the first word where they differ).

>>> len(list(all_words(["a", "b"], 2)))      # 1 + 4 + 16 words
21
>>> [sorted(letter) for letter in difference("F(a & F b)", "F(a & X F b)", max_len=3)]
[['a', 'b']]
>>> difference("!(a | b)", "!a & !b") is None
True
"""
from __future__ import annotations

import itertools
import random as _random

from labkit.ltl.semantics import holds
from labkit.ltl.syntax import (
    FALSE, TRUE, And, Finally, Formula, Globally, Implies, Next, Not, Or, Prop, Release,
    StrongRelease, Until, WeakUntil, parse,
)

__all__ = ["all_letters", "all_words", "random_formula", "difference"]


def all_letters(aps) -> list:
    """Every letter over ``aps`` (``2^|aps|`` frozensets), the empty letter first."""
    aps = sorted(aps)
    return [frozenset(c) for r in range(len(aps) + 1) for c in itertools.combinations(aps, r)]


def all_words(aps, max_len: int):
    """Every word over ``aps`` of length 0 .. ``max_len``, shortest first (tuples)."""
    letters = all_letters(aps)
    for n in range(max_len + 1):
        yield from itertools.product(letters, repeat=n)


def random_formula(rng=None, aps=("a", "b", "c"), size: int = 6, cosafe: bool = False) -> Formula:
    """A random formula with about ``size`` operators over ``aps``.

    With ``cosafe=True`` it is built from the co-safe fragment only (literals, ``&``,
    ``|``, ``X``, ``F``, ``U``, ``M``, and ``->`` with a Boolean left side).
    """
    rng = rng if rng is not None else _random.Random()
    aps = list(aps)

    def literal():
        r = rng.random()
        if r < 0.06:
            return rng.choice((TRUE, FALSE))
        p = Prop(rng.choice(aps))
        return Not(p) if r < 0.4 else p

    def boolean(n):
        if n <= 0:
            return literal()
        k = rng.randint(0, n - 1)
        cls = rng.choice((And, Or))
        return cls((boolean(k), boolean(n - 1 - k)))

    def go(n):
        if n <= 0:
            return literal()
        unary = (Next, Finally) if cosafe else (Next, Finally, Globally, Not)
        binary = (And, Or, Until, StrongRelease) if cosafe else (And, Or, Until, Release,
                                                                 WeakUntil, StrongRelease, Implies)
        if rng.random() < 0.35:
            return rng.choice(unary)(go(n - 1))
        k = rng.randint(0, n - 1)
        cls = rng.choice(binary)
        if cosafe and rng.random() < 0.1:
            return Implies(boolean(k), go(n - 1 - k))
        left, right = go(k), go(n - 1 - k)
        return cls((left, right)) if cls in (And, Or) else cls(left, right)

    return go(size)


def difference(f, g, aps=None, max_len: int = 4):
    """The first word (shortest first) on which ``f`` and ``g`` disagree, or ``None``.

    Parameters
    ----------
    f, g : Formula or str
    aps : iterable of str, optional
        The propositions to build words from (default: those of ``f`` and ``g``).
    max_len : int
        Words of length 0 .. max_len are tried: ``2^(|aps|·max_len)`` of the longest.
    """
    f = parse(f) if isinstance(f, str) else f
    g = parse(g) if isinstance(g, str) else g
    aps = sorted(f.aps | g.aps) if aps is None else sorted(aps)
    for word in all_words(aps, max_len):
        if holds(f, word) != holds(g, word):
            return word
    return None
