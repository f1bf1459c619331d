"""``labkit book``: the executed course as a static site, read from the file system.

The whole book is built once per test run under ``LABKIT_FAST=1`` (shared by the xdist
workers through a lock), then every page and image link is resolved on disk, and a real
chromium opens the index and a notebook page from ``file://`` and finds every image loaded
without one request to the network.
"""
import fcntl
import html
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from PIL import Image

from labkit import figures
from labkit.book import build, course_map, find_notebooks, imported_modules, paper_references, rewrite_links
from labkit.errors import LabkitError

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


class Links(HTMLParser):
    """Every href/src of a page (with its tag) and every id it defines."""

    def __init__(self, text):
        super().__init__()
        self.links, self.ids = [], set()
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        for key in ("href", "src"):
            if attrs.get(key) is not None:
                self.links.append((tag, key, attrs[key]))


@pytest.fixture(scope="session")
def book(tmp_path_factory):
    """The instructor book of the course, built once for all workers of this run."""
    uid = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    base = tmp_path_factory.getbasetemp()
    out = base.parent / f"labkit-book-{uid}" if uid else base / "labkit-book"
    with open(f"{out}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (out / "index.html").exists():
            build(out, notebooks=ROOT / "notebooks", progress=False)
    return out


def pages(book):
    return sorted(book.glob("*.html"))


def test_a_page_per_notebook_and_an_index(book):
    assert [p.name for p in pages(book)] == sorted([f"{p.stem}.html" for p in NOTEBOOKS] + ["index.html"])


def test_every_page_and_image_link_resolves_and_nothing_comes_from_the_network(book):
    checked = 0
    for page in pages(book):
        parsed = Links(page.read_text())
        for tag, key, link in parsed.links:
            url = urlsplit(link)
            if url.scheme or link.startswith("//"):
                # an outside page may be linked to, never loaded from
                assert tag == "a" and url.scheme in ("http", "https"), f"{page.name}: <{tag} {key}={link}>"
                continue
            target = page if not url.path else (page.parent / unquote(url.path)).resolve()
            assert target.is_file(), f"{page.name}: <{tag} {key}={link}> points to nothing"
            assert book.resolve() in target.resolve().parents, f"{page.name}: {link} leaves the book"
            if url.fragment and target.suffix == ".html":
                ids = parsed.ids if target == page else Links(target.read_text()).ids
                # a browser tries the fragment as written, then percent-decoded
                assert {url.fragment, unquote(url.fragment)} & ids, f"{page.name}: {link}: no such anchor"
            if tag == "img":
                with Image.open(target) as image:
                    assert image.width > 0 and image.height > 0
            checked += 1
        assert "<script src" not in page.read_text() and 'rel="stylesheet"' not in page.read_text()
    assert checked > 100


def test_pages_link_the_index_and_their_neighbours(book):
    stems = [p.stem for p in NOTEBOOKS]
    for k, stem in enumerate(stems):
        hrefs = [link for tag, _, link in Links((book / f"{stem}.html").read_text()).links if tag == "a"]
        assert "index.html" in hrefs
        assert (k == 0) or f"{stems[k - 1]}.html" in hrefs
        assert (k == len(stems) - 1) or f"{stems[k + 1]}.html" in hrefs


def test_every_registered_figure_is_reachable_with_its_caption(book):
    index = html.unescape((book / "index.html").read_text())
    for name, notebook, caption in figures.listing():
        page = html.unescape((book / f"{notebook}.html").read_text())
        anchor = f'id="fig-{name}"'
        assert anchor in page, f"{name}: no caption anchor in {notebook}.html"
        assert caption in page and caption in index
        if (book / "figures" / f"{name}.png").exists():  # drawn apart: shown at the end of its page
            assert f'src="figures/{name}.png"' in page
        else:  # drawn by the notebook: the caption follows the cell that drew it
            before = page[:page.index(anchor)]
            assert before.rfind("<img") > before.rfind('class="jp-Cell ')


def test_the_task2_animation_is_an_animated_gif_on_its_page(book):
    page = (book / "07_pick_and_place.html").read_text()
    gifs = [link for tag, _, link in Links(page).links if tag == "img" and link.endswith(".gif")]
    assert len(gifs) == 1
    with Image.open(book / gifs[0]) as gif:
        assert gif.format == "GIF" and gif.n_frames > 5


def test_links_between_notebooks_point_to_pages(book):
    page = (book / "01_ltl_semantics.html").read_text()
    # the markdown says `notebooks/02_dfa_construction.ipynb`: on the page it links the next page
    assert re.search(r'<a href="02_dfa_construction.html"><code>notebooks/02_dfa_construction.ipynb</code></a>', page)
    assert not re.search(r'href="[^"]*\.ipynb', "".join(p.read_text() for p in pages(book)))


def test_the_index_holds_the_course_map(book):
    index = (book / "index.html").read_text()
    rows = re.findall(r"<tr><td>(.*?)</td></tr>", index, re.S)
    stages = course_map(NOTEBOOKS)
    assert len(rows) == len(stages) == len(NOTEBOOKS)
    for row, stage in zip(rows, stages):
        assert f'<a href="{stage.stem}.html">{stage.stem}</a>' in row
        assert all(f"<code>{x.id}</code>" in row for x in stage.exercises)
        assert all(f">{name}</a>" in row for name in stage.figures)


# ----------------------------------------------------------------------------- the real browser
def test_chromium_opens_the_index_and_a_page_from_the_file_system(book, offline_page, tmp_path):
    page = offline_page
    page.goto((book / "index.html").as_uri())
    assert page.title() == "labkit: the course"
    assert page.locator("table tbody tr").count() == len(NOTEBOOKS)
    page.screenshot(path=str(tmp_path / "index.png"), full_page=True)

    page.click("text=07_pick_and_place")  # a link of the course map, followed by the browser
    page.wait_for_load_state("load")
    assert page.url.endswith("/07_pick_and_place.html")
    images = page.evaluate("""() => Array.from(document.images).map(i => ({
        src: i.getAttribute('src'), complete: i.complete, width: i.naturalWidth, height: i.naturalHeight}))""")
    assert len(images) >= 8, images
    broken = [i for i in images if not (i["complete"] and i["width"] > 0 and i["height"] > 0)]
    assert not broken, broken
    assert any(i["src"].endswith(".gif") for i in images)
    page.screenshot(path=str(tmp_path / "07.png"), full_page=False)
    assert page.blocked == [], f"the page asked the network for {page.blocked}"


# ----------------------------------------------------------------------------- the course map
def _readme_course_map():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Course map"):]
    rows = []
    for line in section.splitlines()[2:]:
        if not line.startswith("| ["):
            if rows:
                break
            continue
        notebook, concept, modules, exercises = [c.strip() for c in line.strip("|").split(" | ")]
        name, link = re.fullmatch(r"\[(.+)\]\((.+)\)", notebook).groups()
        rows.append({"name": name, "link": link, "packages": set(re.findall(r"`(labkit\.\w+)", modules)),
                     "exercises": _readme_exercises(exercises)})
    return rows


def _readme_exercises(cell):
    """``{id: (points, names)}`` from text such as ```02-build` `build_dfa`, `02-minimise` `minimise` (3 pts each)``."""
    parts = re.split(r"`(\d\d-[\w-]+)`", cell)
    found, each = {}, None
    for ex_id, text in reversed(list(zip(parts[1::2], parts[2::2]))):
        m = re.search(r"\((\d+(?:\.\d+)?)(?: pts)?( each)?\)", text)
        if m and m.group(2):
            each = float(m.group(1))
        points = float(m.group(1)) if m else each
        found[ex_id] = (points, set(re.findall(r"`(\w+)`", text)))
    return dict(reversed(list(found.items())))


def test_the_readme_course_map_agrees_with_the_notebooks():
    readme, derived = _readme_course_map(), course_map(NOTEBOOKS)
    assert [r["name"] for r in readme] == [s.stem for s in derived]
    for row, stage in zip(readme, derived):
        assert (ROOT / row["link"]).resolve() == (ROOT / "notebooks" / f"{stage.stem}.ipynb").resolve()
        packages = {".".join(m.split(".")[:2]) for m in stage.modules}
        assert row["packages"] <= packages, f"{stage.stem}: the README names {row['packages'] - packages}"
        assert list(row["exercises"]) == [x.id for x in stage.exercises], stage.stem
        for x in stage.exercises:
            points, names = row["exercises"][x.id]
            assert points == x.points, f"{x.id}: README says {points} points, the notebook {x.points}"
            assert names <= set(x.names), f"{x.id}: README names {names - set(x.names)}"


def test_readme_exercise_parser_reads_points_each():
    assert _readme_exercises("`02-a` `f`, `02-b` `g` (3 pts each)") == {"02-a": (3.0, {"f"}), "02-b": (3.0, {"g"})}
    assert _readme_exercises("`03-x` `h` (2), `03-y` two names (4 pts)") == {"03-x": (2.0, {"h"}), "03-y": (4.0, set())}


def test_course_map_reads_titles_references_modules_and_exercises():
    by_stem = {s.stem: s for s in course_map(NOTEBOOKS)}
    two = by_stem["02_dfa_construction"]
    assert two.title.startswith("02 · ") and {"§3.2", "Fig. 3", "Table 1"} <= set(two.references)
    assert {"labkit.ltl.automata", "labkit.ltl.draw", "labkit.ltl.progression"} <= set(two.modules)
    assert [(x.id, x.points) for x in two.exercises] == [("02-progression", 3), ("02-build", 3), ("02-minimise", 3)]
    assert set(two.figures) == {n for n, nb, _ in figures.listing() if nb == "02_dfa_construction"}


def test_imported_modules_follow_names_to_where_they_are_defined():
    code = "import labkit.robot\nfrom labkit.control import viz as v\nv.fig_planar_path()\n%matplotlib inline\n"
    assert imported_modules(code) == ("labkit.control.viz", "labkit.robot")
    assert paper_references("Figure 2a and §3.1, eqs. (4–6)") == ("§3.1", "Fig. 2a", "eq. 4–6")


def test_rewrite_links_leaves_other_links_alone():
    pages = {"01_x.ipynb": "01_x.html"}
    text = "[a](01_x.ipynb) [b](other.ipynb) [c](https://x.org/01_x.ipynb) <a href='01_x.ipynb#s'>d</a> `01_x.ipynb`"
    assert rewrite_links(text, pages) == (
        "[a](01_x.html) [b](other.ipynb) [c](https://x.org/01_x.ipynb) <a href='01_x.html#s'>d</a> [`01_x.ipynb`](01_x.html)")


# ----------------------------------------------------------------------------- student book, errors
def test_the_student_book_shows_released_notebooks_with_their_unsolved_checks(tmp_path):
    src = tmp_path / "course"
    src.mkdir()
    for stem in ("01_ltl_semantics",):
        (src / f"{stem}.ipynb").write_text((ROOT / "notebooks" / f"{stem}.ipynb").read_text())
    result = build(tmp_path / "site", notebooks=src, student=True, progress=False)
    page = (tmp_path / "site" / "01_ltl_semantics.html").read_text()
    assert "YOUR CODE HERE" in page and "BEGIN SOLUTION" not in page
    assert "NotImplementedError" in page  # the visible check of the unsolved exercise, shown
    assert "student version" in (tmp_path / "site" / "index.html").read_text()
    assert [p.name for p in result.pages] == ["01_ltl_semantics.html"]
    assert list(src.iterdir()) == [src / "01_ltl_semantics.ipynb"]  # the release went elsewhere


def labkit(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "labkit.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_a_failing_instructor_notebook_is_a_clean_error_naming_notebook_and_cell(tmp_path):
    import nbformat
    from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

    nb = new_notebook(cells=[new_markdown_cell("# broken"), new_code_cell("x = 1"), new_code_cell("1 / 0")],
                      metadata={"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}})
    (tmp_path / "nb").mkdir()
    nbformat.write(nb, tmp_path / "nb" / "09_broken.ipynb")
    r = labkit("book", "--out", str(tmp_path / "site"), "--notebooks", str(tmp_path / "nb"))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith("labkit: error: 09_broken.ipynb: cell 2 failed: ZeroDivisionError"), r.stderr


def test_missing_notebooks_are_a_clean_error(tmp_path):
    r = labkit("book", "--out", str(tmp_path / "site"), "--notebooks", str(tmp_path / "none"))
    assert r.returncode == 2 and r.stderr.strip() == f"labkit: error: --notebooks {tmp_path / 'none'}: no such folder"
    with pytest.raises(LabkitError, match="holds no .ipynb"):
        find_notebooks(tmp_path)
    assert find_notebooks() == NOTEBOOKS  # ./notebooks of the checkout (the tests run from it) or beside labkit


def test_without_a_browser_the_test_is_skipped_with_its_reason_outside_ci_and_fails_in_ci(monkeypatch, tmp_path):
    helpers = sys.modules["labkit_test_browser"]
    monkeypatch.setattr(helpers, "CHROMIUM", tmp_path / "no-chromium")
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match=r"no real browser here: no chromium at .*no-chromium.*apt-get install -y chromium"):
        helpers.require_browser()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="browser test in CI: no chromium at"):
        helpers.require_browser()


class _LostWakeUp:
    """A kernel channel whose poll sleeps its whole timeout when nothing was queued as it began,
    and only then looks again: a message queued meanwhile waits for the poll's end."""

    def __init__(self, ready_after: float | None):
        import time

        self.ready_at = None if ready_after is None else time.monotonic() + ready_after
        self.polls = []

    def _ready(self):
        import time

        return self.ready_at is not None and time.monotonic() >= self.ready_at

    async def get_msg(self, timeout=None):
        import asyncio
        from queue import Empty

        self.polls.append(timeout)
        if not self._ready():
            await asyncio.sleep(3600 if timeout is None else timeout)
        if self._ready():
            return {"msg_type": "execute_reply"}
        raise Empty


def _wait(get, timeout):
    """``await get(timeout=timeout)`` on an event loop of its own, in a thread of its own (this
    thread may already run one: Playwright's sync API does)."""
    import asyncio
    import threading

    out = {}

    def run():
        try:
            out["value"] = asyncio.run(get(timeout=timeout))
        except BaseException as exc:   # handed to the test's thread
            out["error"] = exc

    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    if "error" in out:
        raise out["error"]
    return out["value"]


def test_kernel_waits_are_cut_into_short_polls(monkeypatch):
    """notebook_client's channels: a reply whose wake-up is lost is read within a slice of its
    arrival, not at the timeout; with no reply the wait still ends at its timeout."""
    import time
    from queue import Empty

    from labkit import book

    monkeypatch.setattr(book, "POLL_SLICE", 0.05)
    late = _LostWakeUp(ready_after=0.2)
    t0 = time.monotonic()
    assert _wait(book._sliced(late.get_msg), 30)["msg_type"] == "execute_reply"
    assert time.monotonic() - t0 < 1.0 and max(late.polls) <= 0.05   # one poll of 30 s would take 30 s
    forever = _LostWakeUp(ready_after=0.2)
    assert _wait(book._sliced(forever.get_msg), None)["msg_type"] == "execute_reply"
    never = _LostWakeUp(ready_after=None)
    t0 = time.monotonic()
    with pytest.raises(Empty):
        _wait(book._sliced(never.get_msg), 0.3)
    assert 0.3 <= time.monotonic() - t0 < 1.0


def test_a_notebook_runs_with_the_sliced_client(tmp_path):
    import nbformat

    from labkit.book import notebook_client

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 6 * 7"), nbformat.v4.new_code_cell("print(x)")])
    notebook_client(nb, timeout=120, kernel_name="python3").execute()
    assert nb.cells[1].outputs[0]["text"] == "42\n"
