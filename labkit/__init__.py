"""labkit: the reference code of a course on manipulation task planning.

The paper rebuilt here is Pereira & Adorno, "Manipulation Task Planning with
Constrained Kinematic Controller": co-safe LTL -> DFA -> abstraction graph ->
product graph -> Dijkstra plan -> VFI-constrained QP controller on a Kinova JACO.

Layers (lower never import higher): ``ltl`` < ``planning``; ``robot`` < ``control``
< ``sim``; ``grading`` on top. ``labkit.errors`` is the leaf every layer may use.
"""
import os

__version__ = "0.1.0"


def fast_mode() -> bool:
    """True when ``LABKIT_FAST=1``: notebooks and figures shrink long runs (tests set it)."""
    return os.environ.get("LABKIT_FAST", "") not in ("", "0")
