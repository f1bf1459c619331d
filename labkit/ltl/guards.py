"""Guards: the letters of one DFA edge as a small Boolean formula (Spot's edge labels).

An edge's letters arrive as disjoint cubes (paths of a state's decision diagram). Up to
12 propositions they are minimised exactly into prime implicants (Quine–McCluskey) and
covered greedily (essential primes first), then literals common to every term are
factored out: ``!pmh & (!pob | !psp)``. Letters an exclusive alphabet forbids are
don't-cares, so ``p0 & !p1 & !p2`` becomes ``p0``. Wider guards are read off the
diagram as a factored formula, as Spot prints a BDD.

>>> lits = [(Not(Prop(n)), Prop(n)) for n in ("a", "b")]
>>> print(minimal_guard([(0b01, 0b00), (0b11, 0b01)], lits, ()))   # !a | a & !b
!a | !b
>>> print(minimal_guard([(0b11, 0b01)], lits, (0b11,)))            # a & !b, a/b exclusive
a
"""
from __future__ import annotations

from labkit.ltl.syntax import TRUE, FALSE, And, Formula, Not, Prop, conj, disj

__all__ = ["minimal_guard", "diagram_guard"]


def minimal_guard(cubes, lits, group_masks, capacity=()):
    """A small sum of products for the union of disjoint ``cubes`` (``(mask, value)``
    bit pairs over the propositions); ``lits[i]`` is ``(!p_i, p_i)``; ``group_masks`` are
    the exclusive groups as bitmasks and ``capacity`` holds ``(mask, k)`` pairs, at most k
    true (their impossible letters are don't-cares).
    ``None`` when more than 12 propositions are involved (use :func:`diagram_guard`)."""
    support = 0
    for mask, _ in cubes:
        support |= mask
    vars_ = [i for i in range(len(lits)) if support >> i & 1]
    k = len(vars_)
    if k == 0:
        return TRUE
    if k > 12:         # too wide for minterms: read it off the diagram instead
        return None
    local = {v: j for j, v in enumerate(vars_)}

    def to_local(x):
        return sum(1 << local[v] for v in vars_ if x >> v & 1)

    on = set()
    for mask, value in cubes:
        free = [j for j, v in enumerate(vars_) if not mask >> v & 1]
        base = to_local(value)
        for sub in range(1 << len(free)):
            on.add(base | sum(1 << free[b] for b in range(len(free)) if sub >> b & 1))
    groups = [(to_local(g), 1) for g in group_masks if bin(g & support).count("1") > 1]
    groups += [(to_local(g), c) for g, c in capacity if bin(g & support).count("1") > c]
    if not groups and len(cubes) == 1:
        return _cube(*cubes[0], lits)
    dc = {m for m in range(1 << k) if any(bin(m & g).count("1") > c for g, c in groups)} - on
    full = (1 << k) - 1
    if len(on) + len(dc) == 1 << k:
        return TRUE
    primes = _primes(on | dc, k)
    chosen = _cover(primes, on)
    # back to global (mask, value): prime (value, dcmask) over local bits
    terms = []
    for value, dcm in chosen:
        care = full & ~dcm
        terms.append((sum(1 << vars_[j] for j in range(k) if care >> j & 1),
                      sum(1 << vars_[j] for j in range(k) if value >> j & 1)))
    return _sop(terms, lits)


def diagram_guard(nodes, n, dst, lits, memo=None) -> Formula:
    """The letters from diagram node ``n`` to state ``dst`` as a factored formula
    (``v & hi | !v & lo``, simplified), the way Spot prints a BDD."""
    memo = {} if memo is None else memo
    if n < 0:
        return TRUE if ~n == dst else FALSE
    r = memo.get(n)
    if r is None:
        var, lo, hi = nodes[n]
        g0, g1 = diagram_guard(nodes, lo, dst, lits, memo), diagram_guard(nodes, hi, dst, lits, memo)
        neg_v, v = lits[var]
        if g0 == TRUE:
            r = disj(neg_v, g1)
        elif g1 == TRUE:
            r = disj(v, g0)
        else:
            r = disj(conj(v, g1), conj(neg_v, g0))
        memo[n] = r
    return r


def _primes(minterms, k):
    """Prime implicants ``(value, dcmask)`` of a set of minterms (Quine–McCluskey)."""
    current = {(m, 0) for m in minterms}
    primes = set()
    while current:
        merged, used = set(), set()
        for value, dcm in current:
            for b in range(k):
                bit = 1 << b
                if dcm & bit or value & bit:
                    continue
                other = (value | bit, dcm)
                if other in current:
                    merged.add((value, dcm | bit))
                    used.add((value, dcm))
                    used.add(other)
        primes |= current - used
        current = merged
    return primes


def _covers(prime, m):
    value, dcm = prime
    return (m & ~dcm) == value


def _cover(primes, on):
    """Essential primes first, then greedily the prime covering most, fewest literals."""
    primes = sorted(primes, key=lambda p: (-bin(p[1]).count("1"), p))
    left, chosen = set(on), []
    for m in sorted(on):
        hit = [p for p in primes if _covers(p, m)]
        if len(hit) == 1 and hit[0] not in chosen:
            chosen.append(hit[0])
    for p in chosen:
        left -= {m for m in left if _covers(p, m)}
    while left:
        best = max(primes, key=lambda p: (sum(_covers(p, m) for m in left), bin(p[1]).count("1")))
        chosen.append(best)
        left -= {m for m in left if _covers(best, m)}
    return chosen


def _cube(mask, value, lits) -> Formula:
    """One cube as a conjunction, in :func:`conj`'s order (propositions, then negations)."""
    pos = [lits[i][1] for i in range(len(lits)) if mask >> i & 1 and value >> i & 1]
    neg_ = [lits[i][0] for i in range(len(lits)) if mask >> i & 1 and not value >> i & 1]
    items = tuple(pos + neg_)
    return items[0] if len(items) == 1 else And(items) if items else TRUE


def _sop(terms, lits) -> Formula:
    """``|`` of ``&``-terms given as (mask, value) cubes, common literals factored out."""
    if len(terms) == 1:
        return _cube(*terms[0], lits)
    sets = [frozenset(lits[i][value >> i & 1] for i in range(len(lits)) if mask >> i & 1)
            for mask, value in terms]
    common = frozenset.intersection(*sets)
    rest = disj(*(conj(*(t - common)) for t in sets))
    return conj(*common, rest)
