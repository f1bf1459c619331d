"""The positioned error message of a formula: the caret sits under the offending character."""
import pytest

from labkit.errors import LTLSyntaxError
from labkit.ltl import parse


@pytest.mark.parametrize("text, bad", [("F(a &", len("F(a &")), ("F a &\n  (b | ", len("F a &\n  (b | ")),
                                        ("G\tx y", 4), ("a &\n\n  ) b", len("a &\n\n  "))])
def test_caret_points_at_the_offset_on_its_own_line(text, bad):
    with pytest.raises(LTLSyntaxError) as info:
        parse(text)
    err = info.value
    assert err.pos == bad
    *_, line, caret = str(err).split("\n")
    start = text.rfind("\n", 0, bad) + 1
    assert line == "  " + text[start:].split("\n")[0]
    assert caret.index("^") == 2 + bad - start
    assert ("line " in str(err)) == ("\n" in text)
