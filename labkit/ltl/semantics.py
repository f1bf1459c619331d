"""Finite-trace semantics of LTL: ``holds(formula, word)`` by the recursive definitions.

A *word* is a sequence of letters; a *letter* is the set of propositions that are true
at that step (paper §2.1: σ = A0 A1 A2 ...). Any iterable of names is a letter; a bare
string is the letter holding just that one name.

The definitions are those of LTL on finite traces (LTLf, De Giacomo & Vardi 2013) at
positions ``0 <= i < n`` of a word of length ``n``:

- ``X φ`` is a *strong* next: position ``i + 1`` exists and satisfies φ;
- ``F φ``, ``G φ``, ``φ U ψ`` quantify over the positions ``i .. n-1`` only;
- ``φ R ψ = !(!φ U !ψ)``, ``φ W ψ = φ U ψ | G φ``, ``φ M ψ = ψ U (φ & ψ)``.

**The empty word satisfies no formula** (not even ``true``): there is no position 0 to
evaluate at. LTLf is defined over nonempty traces; extending it by "false" keeps every
DFA's initial state non-accepting, and it is what :func:`labkit.ltl.to_dfa` builds.

>>> sigma = [{"a0", "a1"}, {"a0"}] * 3          # the paper's A0 A1 A0 A1 ...
>>> holds(parse("G a0 & G !a2"), sigma), holds(parse("X !a1"), sigma)
(True, True)
>>> holds(parse("X true"), [{"a"}]), holds(parse("X true"), [{"a"}, set()])
(False, True)
"""
from __future__ import annotations

from labkit.ltl.syntax import (
    And, Const, Equiv, Finally, Formula, Globally, Implies, Next, Not, Or, Prop, Release,
    StrongRelease, Until, WeakUntil, Xor, parse,
)

__all__ = ["holds", "as_letter"]


def as_letter(letter) -> frozenset:
    """A letter as a frozenset of names; a bare string is a one-name letter."""
    if isinstance(letter, str):
        return frozenset((letter,))
    return letter if isinstance(letter, frozenset) else frozenset(letter)


def holds(formula: Formula, word) -> bool:
    """Does the finite ``word`` satisfy ``formula`` (at its first position)?

    Parameters
    ----------
    formula : Formula or str
        A formula (a string is parsed first).
    word : sequence of letters
        Each letter an iterable of the names of the true propositions.

    Returns
    -------
    bool
        ``False`` for the empty word (see the module docstring).

    Examples
    --------
    >>> phi1 = parse("E(meat@heat & salad@pers & X E meat@pers)")
    >>> holds(phi1, [{"meat@heat", "salad@pers"}, set(), {"meat@pers", "salad@pers"}])
    True
    >>> holds(phi1, [{"meat@heat", "salad@pers", "meat@pers"}])
    False
    """
    if isinstance(formula, str):
        formula = parse(formula)
    w = [as_letter(a) for a in word]
    if not w:
        return False
    memo: dict = {}
    return _sat(formula, 0, w, memo)


def _sat(f: Formula, i: int, w: list, memo: dict) -> bool:
    key = (f, i)
    if key in memo:
        return memo[key]
    n, t = len(w), type(f)
    if t is Const:
        r = f.value
    elif t is Prop:
        r = f.name in w[i]
    elif t is Not:
        r = not _sat(f.arg, i, w, memo)
    elif t is And:
        r = all(_sat(a, i, w, memo) for a in f.args)
    elif t is Or:
        r = any(_sat(a, i, w, memo) for a in f.args)
    elif t is Implies:
        r = (not _sat(f.left, i, w, memo)) or _sat(f.right, i, w, memo)
    elif t is Equiv:
        r = _sat(f.left, i, w, memo) == _sat(f.right, i, w, memo)
    elif t is Xor:
        r = _sat(f.left, i, w, memo) != _sat(f.right, i, w, memo)
    elif t is Next:
        r = i + 1 < n and _sat(f.arg, i + 1, w, memo)
    elif t is Finally:
        r = any(_sat(f.arg, k, w, memo) for k in range(i, n))
    elif t is Globally:
        r = all(_sat(f.arg, k, w, memo) for k in range(i, n))
    elif t is Until:
        r = any(_sat(f.right, k, w, memo) and all(_sat(f.left, j, w, memo) for j in range(i, k))
                for k in range(i, n))
    elif t is Release:    # every position has right, or some earlier position had left
        r = all(_sat(f.right, k, w, memo) or any(_sat(f.left, j, w, memo) for j in range(i, k))
                for k in range(i, n))
    elif t is WeakUntil:
        r = _sat(Until(f.left, f.right), i, w, memo) or _sat(Globally(f.left), i, w, memo)
    elif t is StrongRelease:
        r = _sat(Until(f.right, And((f.left, f.right))), i, w, memo)
    else:
        raise TypeError(f"not a formula node: {f!r}")
    memo[key] = r
    return r
