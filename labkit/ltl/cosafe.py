"""Negation normal form and the syntactic co-safe fragment (paper §2.1).

Co-safe formulas (Kupferman & Vardi 2001) are those whose satisfaction is witnessed by
a finite prefix. Syntactically: after pushing negations down to the propositions
(negation normal form), only ``X``, ``F``, ``U``, ``M`` and ``&``, ``|`` over literals
(``a``, ``!a``, ``true``, ``false``) remain. ``G``, ``R`` and ``W`` ask something of
every future position, which no finite prefix can guarantee.

On finite words ``X`` is a *strong* next, so ``!X a`` means "the word ends here or the
next letter lacks ``a``" (a weak next). It has no form without a negated ``X`` and is
therefore refused, although Spot (on infinite words) rewrites it to ``X !a``.

>>> print(nnf(parse("!(a U b) | !(c -> F d)")))
!a R !b | c & G !d
>>> is_cosafe(parse("F(a & X F b)")), is_cosafe(parse("!F a"))
(True, False)
"""
from __future__ import annotations

from labkit.errors import NotCoSafeError
from labkit.ltl.syntax import (
    And, Const, Equiv, Finally, Formula, Globally, Implies, Next, Not, Or, Prop, Release,
    StrongRelease, Until, WeakUntil, Xor, parse,
)

__all__ = ["nnf", "is_cosafe", "check_cosafe", "cosafe_violation"]

_DUAL = {Until: Release, Release: Until, WeakUntil: StrongRelease, StrongRelease: WeakUntil}


def nnf(f: Formula) -> Formula:
    """Negation normal form: ``!`` only in front of propositions (or of an ``X``, see above).

    ``->``, ``<->`` and ``xor`` are expanded; ``!F`` becomes ``G!``, ``!(a U b)`` becomes
    ``!a R !b`` and so on; the result is equivalent to ``f`` on every finite word.

    Examples
    --------
    >>> print(nnf(parse("!(a & X b)")))
    !a | !X b
    >>> print(nnf(parse("!(a & !b) | X c")))
    !a | b | X c
    >>> print(nnf(parse("a <-> b")))
    a & b | !a & !b
    """
    return _nnf(f, False)


def _nnf(f: Formula, negated: bool) -> Formula:
    t = type(f)
    if t is Const:
        return Const(f.value != negated)
    if t is Prop:
        return Not(f) if negated else f
    if t is Not:
        return _nnf(f.arg, not negated)
    if t in (And, Or):
        cls = t if not negated else (Or if t is And else And)
        items = []
        for a in f.args:        # flatten a | (b | c) into a | b | c
            g = _nnf(a, negated)
            items.extend(g.args if type(g) is cls else (g,))
        return cls(tuple(items))
    if t is Implies:
        return _nnf(Or((Not(f.left), f.right)), negated)
    if t is Equiv:
        same = Or((And((f.left, f.right)), And((Not(f.left), Not(f.right)))))
        return _nnf(same, negated)
    if t is Xor:
        return _nnf(Not(Equiv(f.left, f.right)), negated)
    if t is Next:
        inner = Next(_nnf(f.arg, False))
        return Not(inner) if negated else inner
    if t in (Finally, Globally):
        cls = t if not negated else (Globally if t is Finally else Finally)
        return cls(_nnf(f.arg, negated))
    cls = _DUAL[t] if negated else t
    return cls(_nnf(f.left, negated), _nnf(f.right, negated))


_WHY = {
    Globally: "G asks something of every position up to the end, and no finite prefix guarantees that",
    Release: "R may have to hold forever, and no finite prefix guarantees that",
    WeakUntil: "W may be satisfied by its left side holding forever, which no finite prefix guarantees",
}


def cosafe_violation(f: Formula):
    """``None`` if ``f`` is syntactically co-safe, else ``(subformula, reason)`` of NNF(f)."""
    g = nnf(f)
    for sub in g.subformulas():
        t = type(sub)
        if t in _WHY:
            return sub, _WHY[t]
        if t is Not and not isinstance(sub.arg, Prop):
            return sub, ("a negated next is a weak next on finite words (the word may end "
                         "here), which is outside the co-safe fragment")
    return None


def is_cosafe(f: Formula) -> bool:
    """True if ``f`` is in the syntactic co-safe fragment (paper §2.1) after NNF."""
    return cosafe_violation(f) is None


def check_cosafe(f: Formula) -> Formula:
    """Return ``nnf(f)`` if ``f`` is co-safe; raise :class:`NotCoSafeError` otherwise.

    Raises
    ------
    NotCoSafeError
        Naming the offending subformula of the negation normal form and why.

    Examples
    --------
    >>> check_cosafe(parse("!F a"))
    Traceback (most recent call last):
    ...
    labkit.errors.NotCoSafeError: !F a is not co-safe: its negation normal form is G !a; G asks something of every position up to the end, and no finite prefix guarantees that
    """
    bad = cosafe_violation(f)
    if bad is not None:
        sub, why = bad
        g = nnf(f)
        if sub == f:
            where = ""
        elif g == f:
            where = f" it contains {sub};"
        elif sub == g:
            where = f" its negation normal form is {g};"
        else:
            where = f" its negation normal form {g} contains {sub};"
        raise NotCoSafeError(f"{f} is not co-safe:{where} {why}")
    return nnf(f)
