"""nbgrader-style markers in notebook cells: find them, check them, strip them.

An instructor cell marks the reference solution with lines ``### BEGIN SOLUTION`` /
``### END SOLUTION`` and instructor-only asserts with ``### BEGIN HIDDEN TESTS`` /
``### END HIDDEN TESTS``. A marker is a line holding only the marker text (any
indentation). Blocks never nest, and every block is closed in the cell it opens in.

:func:`student_source` turns one cell's source into the student's version: a solution
block inside a function body becomes ``# YOUR CODE HERE`` + ``raise
NotImplementedError()`` at the block's indentation; one at the top level becomes an
empty assignment hint ``name = None`` for each name the block assigns; a hidden-test
block disappears. Every other line is kept byte for byte.

Examples
--------
>>> src = "def f(x):\\n    ### BEGIN SOLUTION\\n    return 2 * x\\n    ### END SOLUTION\\n"
>>> print(student_source(src, where="demo.ipynb cell 3"), end="")
def f(x):
    # YOUR CODE HERE
    raise NotImplementedError()
>>> print(student_source("### BEGIN SOLUTION\\nk = 3\\n### END SOLUTION\\n"), end="")
# YOUR CODE HERE
k = None
"""
from __future__ import annotations

import ast
from dataclasses import dataclass

from labkit.errors import GradingError

BEGIN_SOLUTION, END_SOLUTION = "### BEGIN SOLUTION", "### END SOLUTION"
BEGIN_HIDDEN, END_HIDDEN = "### BEGIN HIDDEN TESTS", "### END HIDDEN TESTS"
_BEGIN = {BEGIN_SOLUTION: "solution", BEGIN_HIDDEN: "hidden"}
_END = {END_SOLUTION: "solution", END_HIDDEN: "hidden"}
YOUR_CODE, YOUR_ANSWER = "# YOUR CODE HERE", "YOUR ANSWER HERE"


@dataclass(frozen=True)
class Block:
    """One marked block: its kind (``"solution"``/``"hidden"``), the 0-based line
    numbers of its BEGIN and END markers, and the BEGIN marker's indentation."""

    kind: str
    begin: int
    end: int
    indent: str


def blocks(source: str, where: str = "cell") -> list[Block]:
    """The marked blocks of one cell's source, in order.

    Raises
    ------
    GradingError
        An END without its BEGIN, a BEGIN inside an open block (nesting), or a block
        still open at the end of the cell; the message names ``where`` and the line.
    """
    found, open_ = [], None
    for i, line in enumerate(source.splitlines()):
        text = line.strip()
        if text in _BEGIN:
            if open_ is not None:
                raise GradingError(f"{where}: line {i + 1}: {text!r} inside the {open_[0]} block "
                                   f"opened at line {open_[1] + 1} (markers do not nest)")
            open_ = (_BEGIN[text], i, line[: len(line) - len(line.lstrip())])
        elif text in _END:
            if open_ is None:
                raise GradingError(f"{where}: line {i + 1}: {text!r} without a matching BEGIN")
            if _END[text] != open_[0]:
                raise GradingError(f"{where}: line {i + 1}: {text!r} closes the {open_[0]} block "
                                   f"opened at line {open_[1] + 1}")
            found.append(Block(open_[0], open_[1], i, open_[2]))
            open_ = None
    if open_ is not None:
        raise GradingError(f"{where}: line {open_[1] + 1}: the {open_[0]} block is never closed "
                           f"(no {END_SOLUTION if open_[0] == 'solution' else END_HIDDEN!r})")
    return found


def _function_lines(source: str) -> list[tuple[int, int]] | None:
    """0-based (``def`` line, last body line) of every function in ``source``; None if
    it does not parse (then indentation decides)."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return None
    return [(node.lineno - 1, node.end_lineno - 1) for node in ast.walk(tree)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))]


def _assigned_names(lines: list[str]) -> list[str]:
    """Names a top-level solution block assigns, in order of first assignment."""
    import textwrap

    try:
        tree = ast.parse(textwrap.dedent("".join(lines)))
    except SyntaxError:
        return []
    names = []

    def add(target):
        if isinstance(target, ast.Name) and target.id not in names:
            names.append(target.id)
        elif isinstance(target, (ast.Tuple, ast.List)):
            for t in target.elts:
                add(t)

    for node in tree.body:
        for target in (node.targets if isinstance(node, ast.Assign) else
                       [node.target] if isinstance(node, (ast.AnnAssign, ast.AugAssign)) else []):
            add(target)
    return names


def student_source(source: str, where: str = "cell", markdown: bool = False) -> str:
    """The student's version of one cell's source (see the module docstring)."""
    found = blocks(source, where)
    if not found:
        return source
    lines = source.splitlines(keepends=True)
    functions = None if markdown else _function_lines(source)
    out, pos = [], 0
    for b in found:
        out.extend(lines[pos:b.begin])
        pos = b.end + 1
        if b.kind == "hidden":
            continue
        eol = "\n" if lines[b.end].endswith("\n") or pos < len(lines) else ""
        if markdown:
            out.append(f"{b.indent}{YOUR_ANSWER}{eol}")
            continue
        inside = (any(first < b.begin <= last for first, last in functions)
                  if functions is not None else bool(b.indent))
        names = [] if inside else _assigned_names(lines[b.begin + 1:b.end])
        body = ([f"{n} = None" for n in names] if names else ["raise NotImplementedError()"])
        replaced = [YOUR_CODE, *body]
        out.extend(f"{b.indent}{text}\n" for text in replaced[:-1])
        out.append(f"{b.indent}{replaced[-1]}{eol}")
    out.extend(lines[pos:])
    return "".join(out)


def has_solution(source: str, where: str = "cell") -> bool:
    """True when the cell holds at least one solution block."""
    return any(b.kind == "solution" for b in blocks(source, where))
