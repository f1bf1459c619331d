"""Errors a user can cause. The CLI prints their message (no traceback) and exits 2.

Every layer raises a subclass of :class:`LabkitError`; the message says what was
wrong and where (position in a formula, field of a scene file, notebook and cell).
"""


class LabkitError(Exception):
    """Base class of every error a user can cause."""


class LTLSyntaxError(LabkitError, ValueError):
    """A formula that does not parse; ``pos`` is the 0-based offset of the problem."""

    def __init__(self, message: str, text: str = "", pos: int = 0):
        self.text, self.pos, self.reason = text, pos, message
        super().__init__(f"{message} at position {pos}{_caret(text, pos)}")


def _caret(text: str, pos: int) -> str:
    """The line of ``text`` holding offset ``pos``, with a caret under it (tabs kept)."""
    if not text:
        return ""
    start = text.rfind("\n", 0, pos) + 1
    end = text.find("\n", pos)
    line = text[start:] if end < 0 else text[start:end]
    pad = "".join("\t" if ch == "\t" else " " for ch in line[: pos - start])
    where = f" (line {text.count(chr(10), 0, pos) + 1})" if "\n" in text else ""
    return f"{where}\n  {line}\n  {pad}^"


class NotCoSafeError(LabkitError, ValueError):
    """A formula outside the syntactic co-safe fragment (paper §2.1)."""


class AutomatonError(LabkitError, ValueError):
    """A malformed automaton, e.g. a HOA file that does not parse."""


class SceneError(LabkitError, ValueError):
    """A scene file or scene-dependent input that is invalid; names the field."""


class ControlError(LabkitError):
    """A controller set up with inconsistent data (shapes, signs, missing geometry)."""


class SimulationError(LabkitError):
    """A simulated run that cannot go on (a step timed out, a broken asset)."""


class GradingError(LabkitError):
    """A broken notebook marker, submission folder or grading configuration."""
