"""The executed course as a static web site: ``labkit book``.

:func:`build` runs every course notebook top to bottom in a fresh kernel (the instructor
versions, or with ``student=True`` the released ones of :func:`labkit.grading.release`,
whose unsolved exercises then show their errors), converts each with nbconvert's ``lab``
template to one HTML page and writes an index with the course map (:func:`course_map`:
notebook → concept → labkit modules → exercises → figures, read from the notebooks, their
imports and the figure registry). The site reads from the file system with no server:

- every link is relative; ``*.ipynb`` links (and code mentions of a course notebook's
  file) point to its page; each page links the index and its neighbours;
- outputs are files beside the page (``NN_name_files/``): figures inline, the GIF playing;
  under each cell that draws a registered figure, its caption from the registry (anchor
  ``#fig-NAME``); a figure its notebook does not draw itself is rendered to ``figures/``;
- nothing is fetched: no require.js, widget manager, MathJax or Mermaid from a CDN (the
  nbconvert CSS is inlined), so maths stays readable as its TeX source and an
  interactive widget shows a note to open the notebook in JupyterLab.

Long runs shrink under ``LABKIT_FAST=1`` as in the tests.
"""
from __future__ import annotations

import ast
import html
import importlib
import inspect
import json
import os
import re
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from labkit.errors import LabkitError

#: Paper references a notebook's text may cite: §3.2, Figure 5 / Fig. 5, Table 1, eq. (8) / eq. 4–6.
PAPER_REF = re.compile(r"§\s?(\d+(?:\.\d+)*)|\bFig(?:ure|\.)\s?(\d+[a-z]?)|\b(Table)\s(\d+)"
                       r"|\beqs?\.\s?\(?(\d+(?:\s?[–-]\s?\d+)?)")
#: Image outputs by preference (the first a cell offers is shown), with their file suffix.
_IMAGE_TYPES = {"image/svg+xml": ".svg", "image/gif": ".gif", "image/png": ".png", "image/jpeg": ".jpg"}


# ----------------------------------------------------------------------------- the course map
@dataclass(frozen=True)
class Exercise:
    """An exercise cell: its id (``02-build``), points and the names it defines."""

    id: str
    points: float
    names: tuple


@dataclass(frozen=True)
class Stage:
    """One row of the course map: a notebook, what it teaches, where the code lives, what is graded."""

    stem: str
    title: str
    references: tuple = ()
    modules: tuple = ()
    exercises: tuple = ()
    figures: tuple = ()

    @property
    def page(self) -> str:
        """The file name of the notebook's page in the book."""
        return f"{self.stem}.html"


def find_notebooks(folder=None) -> list[Path]:
    """The course notebooks: in ``folder``, else ``./notebooks``, else the labkit checkout's."""
    if folder is not None:
        candidates = [Path(folder)]
    else:
        candidates = [Path.cwd() / "notebooks", Path(__file__).resolve().parents[1] / "notebooks"]
    for where in candidates:
        paths = sorted(p for p in where.glob("*.ipynb") if p.is_file()) if where.is_dir() else []
        if paths:
            return paths
        if folder is not None:
            raise LabkitError(f"--notebooks {folder}: {'no such folder' if not where.is_dir() else 'holds no .ipynb'}")
    raise LabkitError("no course notebooks found in ./notebooks or beside labkit; give --notebooks DIR")


def _title(cells, stem: str) -> str:
    for cell in cells:
        if cell.get("cell_type") == "markdown":
            for line in _source(cell).splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    return stem


def _source(cell) -> str:
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def paper_references(text: str) -> tuple:
    """The paper's sections, figures, tables and equations a text cites, normalised and sorted.

    >>> paper_references("the product (§3.2, Figure 5) and eq. (8); Table 1 and eq. 4–6")
    ('§3.2', 'Fig. 5', 'Table 1', 'eq. 4–6', 'eq. 8')
    """
    found = set()
    for section, figure, _, table, equation in PAPER_REF.findall(text):
        if section:
            found.add(f"§{section}")
        elif figure:
            found.add(f"Fig. {figure}")
        elif table:
            found.add(f"Table {table}")
        else:
            found.add("eq. " + re.sub(r"\s?[–-]\s?", "–", equation))
    kind = {"§": 0, "F": 1, "T": 2, "e": 3}
    return tuple(sorted(found, key=lambda r: (kind[r[0]], [int(n) for n in re.findall(r"\d+", r)])))


def imported_modules(code: str) -> tuple:
    """The labkit modules whose code a notebook's cells import, by where each name is defined.

    ``from labkit.ltl import parse`` counts as ``labkit.ltl.syntax``; an imported module
    counts itself, and ``alias.name`` on it counts where ``name`` is defined.

    >>> imported_modules("from labkit.ltl import parse, to_dfa\\nfrom labkit.sim import viz\\nviz.run_image(r)")
    ('labkit.ltl.automata', 'labkit.ltl.syntax', 'labkit.sim.viz')
    """
    lines = [line for line in code.splitlines() if not line.lstrip().startswith(("%", "!"))]
    tree = ast.parse("\n".join(lines))
    found, aliases = set(), {}

    def home(obj, fallback):
        if inspect.ismodule(obj):
            return obj.__name__
        module = getattr(obj, "__module__", None)
        return module if isinstance(module, str) and module.startswith("labkit") else fallback

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("labkit."):
                    found.add(alias.name)
                    aliases[alias.asname or alias.name] = importlib.import_module(alias.name)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("labkit"):
            module = importlib.import_module(node.module)
            for alias in node.names:
                try:
                    obj = importlib.import_module(f"{node.module}.{alias.name}")
                except ImportError:
                    obj = getattr(module, alias.name, None)
                found.add(home(obj, node.module))
                if inspect.ismodule(obj):
                    aliases[alias.asname or alias.name] = obj
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases:
            obj = getattr(aliases[node.value.id], node.attr, None)
            if obj is not None:
                found.add(home(obj, aliases[node.value.id].__name__))
    return tuple(sorted(m for m in found if m not in ("labkit", "labkit.errors")))


def stage(path) -> Stage:
    """The course-map row of one notebook."""
    from labkit.figures import listing

    path = Path(path)
    cells = json.loads(path.read_text())["cells"]
    code = "\n".join(_source(c) for c in cells if c.get("cell_type") == "code")
    text = "\n".join(_source(c) for c in cells if c.get("cell_type") == "markdown")
    exercises = tuple(
        Exercise(meta["exercise"], meta.get("points", 0), tuple(meta.get("names", ())))
        for meta in (c.get("metadata", {}).get("labkit", {}) for c in cells) if "exercise" in meta)
    try:
        modules = imported_modules(code)
    except SyntaxError as exc:
        raise LabkitError(f"{path.name}: a code cell does not parse: {exc}") from None
    return Stage(path.stem, _title(cells, path.stem), paper_references(text), modules, exercises,
                 tuple(name for name, notebook, _ in listing() if notebook == path.stem))


def course_map(paths=None) -> list[Stage]:
    """The course map of the notebooks ``paths`` (default: :func:`find_notebooks`)."""
    return [stage(p) for p in (find_notebooks() if paths is None else paths)]


# ----------------------------------------------------------------------------- links
def rewrite_links(markdown: str, pages: dict) -> str:
    """Point relative ``*.ipynb`` links of a markdown cell to the book's pages; link code mentions too.

    ``pages`` maps a notebook's file name to its page; other links (``https://…``) are kept.

    >>> pages = {"02_dfa.ipynb": "02_dfa.html"}
    >>> rewrite_links("[next](../notebooks/02_dfa.ipynb#top), see `notebooks/02_dfa.ipynb`.", pages)
    '[next](02_dfa.html#top), see [`notebooks/02_dfa.ipynb`](02_dfa.html).'
    """
    def target(m):
        name = m.group("file")
        return f"{m.group('open')}{pages[name]}{m.group('frag') or ''}" if name in pages else m.group(0)

    link = r"(?P<open>\]\(|href=[\"'])(?![\w+.-]+:)[^)\"'\s]*?(?P<file>[\w.-]+\.ipynb)(?P<frag>#[^)\"'\s]*)?"
    markdown = re.sub(link, target, markdown)

    def mention(m):
        name = Path(m.group(1)).name
        return f"[{m.group(0)}]({pages[name]})" if name in pages else m.group(0)

    return re.sub(r"(?<!\[)`([^`\s]*\.ipynb)`(?!\])", mention, markdown)


# ----------------------------------------------------------------------------- building
@dataclass
class Book:
    """A built book: its index page, the notebook pages and seconds spent per notebook."""

    index: Path
    pages: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)
    rendered: list = field(default_factory=list)


def build(out, notebooks=None, student: bool = False, progress=None, timeout: int = 900) -> Book:
    """Execute the course and write it as a static site under ``out``; see the module docstring.

    Parameters
    ----------
    out : path
        the site's folder (``index.html`` and one page per notebook); created if missing.
    notebooks : path, optional
        the folder of the instructor notebooks (default: :func:`find_notebooks`).
    student : bool
        build the released notebooks instead (their unsolved exercises fail visibly).
    progress : bool or None
        a progress bar over the notebooks (None: on a terminal).
    timeout : int
        seconds one cell may run.

    Raises
    ------
    LabkitError
        no notebooks, or (instructor version) a cell that fails: the notebook, cell and error.
    """
    from labkit.progress import bar

    out = Path(out)
    sources = find_notebooks(notebooks)
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="labkit-book-") as tmp:
        if student:
            from labkit.grading import release

            sources = release(sources[0].parent, Path(tmp) / "release")
        stages = course_map(sources)
        out.mkdir(parents=True, exist_ok=True)
        book = Book(out / "index.html")
        pages = {f"{s.stem}.ipynb": s.page for s in stages}
        shown = {}
        steps = bar(list(zip(sources, stages)), desc="book", enabled=progress)
        for k, (path, row) in enumerate(steps):
            if hasattr(steps, "set_description"):
                steps.set_description(f"book {row.stem}")
            t0 = time.perf_counter()
            nb = _execute(path, pages, allow_errors=student, timeout=timeout)
            shown[row.stem] = _mark_figures(nb)
            neighbours = (stages[k - 1] if k else None, stages[k + 1] if k + 1 < len(stages) else None)
            book.pages.append(_write_page(nb, row, neighbours, shown[row.stem], out))
            book.seconds[row.stem] = time.perf_counter() - t0
        book.rendered = _render_missing(stages, shown, out)
        book.seconds["total"] = time.perf_counter() - t_start
        (out / "index.html").write_text(_index(stages, shown, student))
    return book


#: Seconds of one wait on a kernel channel (:func:`notebook_client`).
POLL_SLICE = 1.0


def _sliced(get_msg):
    """``get_msg(timeout)`` of a kernel channel as polls of at most :data:`POLL_SLICE` s: each poll
    that times out looks at the socket once more, so a reply whose wake-up was lost is read
    within a slice instead of at the timeout."""
    from queue import Empty

    from jupyter_core.utils import ensure_async

    async def get(timeout=None):
        end = None if timeout is None else time.monotonic() + timeout
        while True:
            left = POLL_SLICE if end is None else max(0.0, min(POLL_SLICE, end - time.monotonic()))
            try:
                return await ensure_async(get_msg(timeout=left))
            except Empty:
                if end is not None and time.monotonic() >= end:
                    raise
    return get


def notebook_client(nb, **options):
    """nbclient's ``NotebookClient(nb, **options)``, its waits for the kernel's replies and output
    cut into one-second polls.

    A wait on a kernel channel is one poll of the cell's whole timeout, woken when the
    socket's file descriptor signals. That wake-up can be lost: the kernel has replied and
    is idle, and the client sleeps until the cell's timeout (15 minutes, seen four times
    in this project's test runs). A poll that times out checks the socket again, so with
    one-second polls a lost wake-up costs a second.
    """
    from nbclient import NotebookClient

    class Client(NotebookClient):
        async def async_start_new_kernel_client(self):
            kc = await super().async_start_new_kernel_client()
            for channel in (kc.shell_channel, kc.iopub_channel):
                channel.get_msg = _sliced(channel.get_msg)
            return kc

    return Client(nb, **options)


def _execute(path: Path, pages: dict, allow_errors: bool, timeout: int):
    """Run a notebook in a fresh kernel (cwd: its folder) with figures inline; its links rewritten."""
    import nbformat
    from nbclient.exceptions import CellExecutionError

    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            cell.source = rewrite_links(cell.source, pages)
    env = dict(os.environ, MPLBACKEND="module://matplotlib_inline.backend_inline")
    current = {"cell": None}
    client = notebook_client(nb, timeout=timeout, kernel_name="python3", allow_errors=allow_errors,
                            resources={"metadata": {"path": str(path.parent)}},
                            on_cell_start=lambda cell, cell_index: current.update(cell=cell_index))
    try:  # the kernel's own log (not the cells' output) would only clutter the terminal
        client.execute(env=env, stderr=subprocess.DEVNULL)
    except CellExecutionError as exc:
        raise LabkitError(f"{path.name}: cell {current['cell']} failed: {exc.ename}: {exc.evalue}") from None
    nb.metadata.pop("widgets", None)  # widget state needs a widget manager from a CDN
    return nb


def _mark_figures(nb) -> list:
    """Tag every code cell that draws registered figures (and shows an image) with their captions."""
    from labkit.figures import registry, shown_by

    figures, shown = registry(), []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        images = any(set(o.get("data", {})) & set(_IMAGE_TYPES) for o in cell.get("outputs", []))
        names = [n for n in shown_by(cell.source, figures) if n not in shown] if images else []
        if names:
            cell.metadata["labkit_book"] = [{"name": n, "caption": figures[n].caption} for n in names]
            shown += names
    return shown


def _extract_images(nb, folder: str) -> dict:
    """Move each image output into a file ``folder/output_C_I.ext`` (the one image type shown,
    e.g. PNG rather than its JPEG twin); return {file name: bytes}."""
    from base64 import b64decode

    files = {}
    for c, cell in enumerate(nb.cells):
        for i, output in enumerate(cell.get("outputs", [])):
            kinds = [m for m in _IMAGE_TYPES if m in output.get("data", {})]
            if not kinds:
                continue
            mime = kinds[0]
            for other in kinds[1:]:
                del output.data[other]
            name = f"{folder}/output_{c}_{i}{_IMAGE_TYPES[mime]}"
            data = output.data[mime]
            files[name] = data.encode() if mime == "image/svg+xml" else b64decode(data)
            output.metadata.setdefault("filenames", {})[mime] = name
            if mime == "image/svg+xml":
                output["svg_filename"] = name
    return files


def _write_page(nb, row: Stage, neighbours, shown: list, out: Path) -> Path:
    """Convert an executed notebook to its page and write its image files beside it."""
    from labkit.figures import registry

    files = _extract_images(nb, f"{row.stem}_files")
    figures = registry()
    resources = {"labkit": {
        "index": "index.html",
        "prev": neighbours[0] and {"page": neighbours[0].page, "title": neighbours[0].title},
        "next": neighbours[1] and {"page": neighbours[1].page, "title": neighbours[1].title},
        "figures": [{"name": n, "caption": figures[n].caption,
                     "href": f"#fig-{n}" if n in shown else f"figures/{n}.png", "shown": n in shown}
                    for n in row.figures]}}
    body, _ = _exporter().from_notebook_node(nb, resources=resources)
    page = out / row.page
    page.write_text(body)
    for name, data in files.items():
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_bytes(data)
    return page


def _exporter():
    from jinja2 import DictLoader
    from nbconvert import HTMLExporter
    from traitlets.config import Config

    config = Config()
    config.HTMLExporter.template_name = "lab"
    config.HTMLExporter.template_file = "labkit_book.html.j2"
    config.NbConvertBase.display_data_priority = [
        "application/vnd.jupyter.widget-view+json", "text/html", "text/markdown", "image/svg+xml",
        "image/gif", "image/png", "image/jpeg", "text/latex", "text/plain"]
    return HTMLExporter(config=config, extra_loaders=[DictLoader({"labkit_book.html.j2": _PAGE})])


def _render_missing(stages, shown: dict, out: Path) -> list:
    """Render to ``figures/`` the registered figures that their notebook does not draw itself."""
    from labkit.figures import render

    missing = [n for s in stages for n in s.figures if n not in shown.get(s.stem, [])]
    return render(out / "figures", missing, format="png", progress=False) if missing else []


# ----------------------------------------------------------------------------- the index
def _index(stages, shown: dict, student: bool) -> str:
    from labkit import __version__, fast_mode
    from labkit.figures import registry

    figures = registry()
    e = html.escape

    def figure_link(stem, name):
        href = f"{stem}.html#fig-{name}" if name in shown.get(stem, []) else f"figures/{name}.png"
        return f'<a href="{e(href)}" title="{e(figures[name].caption)}">{e(name)}</a>'

    rows = []
    for s in stages:
        modules = "<br>".join(f"<code>{e(package)}</code>: {', '.join(e(n) for n in names)}" if names
                              else f"<code>{e(package)}</code>" for package, names in _by_package(s.modules)) or "—"
        exercises = "<br>".join(
            f"<code>{e(x.id)}</code> {' '.join(f'<code>{e(n)}</code>' for n in x.names)} ({x.points:g} pt{'' if x.points == 1 else 's'})"
            for x in s.exercises) or "—"
        rows.append(
            f'<tr><td><a href="{e(s.page)}">{e(s.stem)}</a></td><td>{e(s.title)}'
            f'{"<br><small>" + e(", ".join(s.references)) + "</small>" if s.references else ""}</td>'
            f"<td>{modules}</td><td>{exercises}</td>"
            f"<td>{'<br>'.join(figure_link(s.stem, n) for n in s.figures) or '—'}</td></tr>")
    captions = "\n".join(
        f"<li>{figure_link(s.stem, n)}: {e(figures[n].caption)} <small>({e(s.stem)})</small></li>"
        for s in stages for n in s.figures)
    version = "student version (released notebooks; unsolved exercises show their errors)" if student \
        else "instructor version (reference solutions)"
    fast = " Built with <code>LABKIT_FAST=1</code>: long runs shrunk." if fast_mode() else ""
    return _INDEX.format(version=version, fast=fast, labkit=e(__version__), rows="\n".join(rows),
                         captions=captions)


def _by_package(modules):
    """``labkit.ltl.syntax, labkit.ltl.draw, labkit.sim`` as ``[(labkit.ltl, [draw, syntax]), (labkit.sim, [])]``."""
    packages = {}
    for module in modules:
        package, _, name = module.rpartition(".") if module.count(".") >= 2 else (module, "", "")
        packages.setdefault(package, [])
        if name:
            packages[package].append(name)
    return [(p, sorted(n)) for p, n in sorted(packages.items())]


_CSS = """
body { font-family: system-ui, sans-serif; }
nav.labkit-nav { display: flex; gap: 1.5em; padding: 0.6em 1em; margin: 0 0 1em 0;
  background: #f3f5f8; border-bottom: 1px solid #d8dde4; font-size: 0.95em; }
nav.labkit-nav a { text-decoration: none; }
.labkit-caption { margin: 0.2em 0 1.2em 7.5em; color: #333; font-size: 0.92em; }
.labkit-caption b { font-family: monospace; font-weight: normal; }
.labkit-note { padding: 0.5em 0.8em; background: #fff8e1; border-left: 3px solid #e0b000; }
.labkit-figures figure { margin: 1em 0; }
.labkit-figures img { max-width: 100%; }
"""

_PAGE = """{%- extends 'index.html.j2' -%}
{% block html_head_js %}{% endblock html_head_js %}
{% block jupyter_widgets %}{% endblock jupyter_widgets %}
{% block html_head_js_mathjax %}{% endblock html_head_js_mathjax %}
{% block html_head_js_mermaidjs %}{% endblock html_head_js_mermaidjs %}
{% block extra_css %}<style type="text/css">""" + _CSS + """</style>{% endblock extra_css %}
{% macro nav(book) -%}
<nav class="labkit-nav"><a href="{{ book.index }}">&#8962; course map</a>
{%- if book.prev %}<a href="{{ book.prev.page }}">&larr; {{ book.prev.title | e }}</a>{% endif %}
{%- if book.next %}<a href="{{ book.next.page }}">{{ book.next.title | e }} &rarr;</a>{% endif %}</nav>
{%- endmacro %}
{% block body_header %}{{ super() }}{{ nav(resources.labkit) }}{% endblock body_header %}
{% block codecell %}{{ super() }}
{%- for f in cell.metadata.get('labkit_book', []) %}
<p class="labkit-caption" id="fig-{{ f.name }}"><b>{{ f.name }}</b> &mdash; {{ f.caption | e }}</p>
{%- endfor %}
{% endblock codecell %}
{% block data_other %}
{%- if 'image/gif' in output.metadata.get('filenames', {}) %}
<div class="jp-RenderedImage jp-OutputArea-output"><img src="{{ output.metadata.filenames['image/gif'] | e }}"></div>
{%- endif %}
{% endblock data_other %}
{% block data_widget_view %}
<div class="labkit-note jp-OutputArea-output">An interactive widget: open this notebook in JupyterLab to use it.</div>
{% endblock data_widget_view %}
{% block body_footer %}
{%- if resources.labkit.figures %}
<section class="labkit-figures jp-RenderedHTMLCommon"><h2>Figures of this notebook</h2>
{%- for f in resources.labkit.figures %}
{%- if f.shown %}
<p><a href="{{ f.href }}"><code>{{ f.name }}</code></a> &mdash; {{ f.caption | e }}</p>
{%- else %}
<figure id="fig-{{ f.name }}"><img src="{{ f.href }}" alt="{{ f.name }}">
<figcaption><code>{{ f.name }}</code> &mdash; {{ f.caption | e }}</figcaption></figure>
{%- endif %}
{%- endfor %}
</section>
{%- endif %}
{{ nav(resources.labkit) }}
{{ super() }}
{% endblock body_footer %}
"""

_INDEX = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1.0">
<title>labkit: the course</title>
<style>
body {{ font-family: system-ui, sans-serif; max-width: 78em; margin: 2em auto; padding: 0 1em; color: #222; }}
table {{ border-collapse: collapse; width: 100%; }}
th, td {{ border: 1px solid #d0d5dc; padding: 0.4em 0.6em; vertical-align: top; text-align: left; }}
th {{ background: #f3f5f8; }}
td small, li small {{ color: #666; }}
code {{ font-size: 0.9em; }}
</style></head>
<body>
<h1>labkit: manipulation task planning with a constrained kinematic controller</h1>
<p>The course of labkit, executed: {version}.{fast} labkit {labkit}.
Every page is a notebook run top to bottom; open the <code>.ipynb</code> in JupyterLab to work on it.</p>
<h2>Course map</h2>
<table>
<thead><tr><th>notebook</th><th>concept (paper)</th><th>labkit modules</th><th>exercises</th><th>figures</th></tr></thead>
<tbody>
{rows}
</tbody></table>
<h2>Figures</h2>
<ul>
{captions}
</ul>
</body></html>
"""
