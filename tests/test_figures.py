"""The figure and benchmark registries, and figures written as PNG, SVG and PDF.

Vector files are checked in their bytes: PDF fonts embedded as TrueType (Type 42, no
Type 3), SVG text kept as ``<text>`` (no glyph outlines), and a camera image inside a
vector file embedded with exactly its own pixels.
"""
import base64
import io
import json
import re
import struct
import subprocess
import sys
import types
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from labkit import bench, figures
from labkit.errors import LabkitError
from labkit.registry import Figure, collect, select

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def labkit(*args):
    return subprocess.run([sys.executable, "-m", "labkit.cli", *args], capture_output=True, text=True)


@pytest.fixture
def fake_modules(monkeypatch):
    """Two stage modules that both declare ``same`` (in FIGURES and in BENCHMARKS)."""
    for name in ("fake_stage_a", "fake_stage_b"):
        module = types.ModuleType(name)
        module.FIGURES = {"same": Figure(lambda: None, "00_tour", "a caption"), name: Figure(lambda: None, "00_tour", "x")}
        module.BENCHMARKS = {"same": lambda quick: [], name: lambda quick: []}
        monkeypatch.setitem(sys.modules, name, module)
    return ("fake_stage_a", "fake_stage_b")


def test_collect_merges_in_order_and_refuses_a_name_declared_twice(fake_modules):
    assert list(collect(fake_modules[:1], "FIGURES")) == ["same", "fake_stage_a"]
    with pytest.raises(ValueError, match="'same' is declared by fake_stage_a and again by fake_stage_b"):
        collect(fake_modules, "FIGURES")


@pytest.mark.parametrize("registry", [figures, bench], ids=["figures", "bench"])
def test_figures_and_bench_share_the_registry_that_refuses_duplicates(registry, fake_modules, monkeypatch):
    monkeypatch.setattr(registry, "SOURCES", fake_modules)
    with pytest.raises(ValueError, match="declared by fake_stage_a and again by fake_stage_b"):
        registry.registry()


def test_select_keeps_the_order_asked_and_names_the_unknown():
    entries = {"a": 1, "b": 2, "c": 3}
    assert select(entries, ["c", "a"], "figure") == ["c", "a"] and select(entries, None, "x") == ["a", "b", "c"]
    with pytest.raises(LabkitError, match=r"unknown benchmark\(s\) z, y; known: a, b, c"):
        select(entries, ["z", "a", "y"], "benchmark")


def test_a_figure_without_caption_is_refused():
    def undocumented():
        return None

    with pytest.raises(ValueError, match="undocumented has no caption"):
        Figure(undocumented, "00_tour")
    assert Figure(undocumented, "00_tour", "given").caption == "given"


def test_every_figure_has_a_one_line_caption_and_an_existing_notebook():
    stems = {p.stem for p in NOTEBOOKS.glob("*.ipynb")}
    listed = figures.listing()
    assert len(listed) == len(figures.registry()) >= 30
    for name, notebook, caption in listed:
        assert notebook in stems, f"{name}: notebook {notebook!r} does not exist"
        assert caption and "\n" not in caption and caption == figures.caption(name)


def test_a_notebook_shows_only_figures_registered_to_it():
    """Where a notebook's code draws a registered figure, the registry names that notebook."""
    registry = figures.registry()
    shown = {}
    for path in sorted(NOTEBOOKS.glob("*.ipynb")):
        cells = json.loads(path.read_text())["cells"]
        code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
        for name in figures.shown_by(code):
            shown[name] = path.stem
    wrong = {n: (nb, registry[n].notebook) for n, nb in shown.items() if registry[n].notebook != nb}
    assert not wrong, f"figure shown in one notebook, registered to another: {wrong}"
    assert len(shown) >= 20  # the scan finds most figures (the rest are drawn by other calls)


def test_shown_by_finds_names_and_public_calls_only():
    registry = figures.registry()
    assert figures.shown_by("x = 'dfa_phi2'; viz.growth_figure ()", registry) == ["dfa_phi2", "planning_growth"]
    assert figures.shown_by("make()\n_coverage_figure()\ngrowth_figure_x()", registry) == []


# ----------------------------------------------------------------------------- files
@pytest.fixture(scope="module")
def pixels():
    """A small random camera image, odd-sized so any resampling would show."""
    return np.random.default_rng(7).integers(0, 256, size=(23, 37, 3), dtype=np.uint8)


def test_png_of_an_image_is_its_pixels(tmp_path, pixels):
    path = figures.save(pixels, tmp_path / "a.png")
    assert np.array_equal(np.asarray(Image.open(path)), pixels)


def test_svg_embeds_an_image_with_exactly_its_pixels(tmp_path, pixels):
    svg = figures.save(Image.fromarray(pixels), tmp_path / "a.svg", dpi=72).read_text()
    images = re.findall(r'<image[^>]*xlink:href="data:image/png;base64,([^"]+)"', svg)
    assert len(images) == 1
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(base64.b64decode(images[0]))).convert("RGB")), pixels)


def _pdf_images(data: bytes):
    """(width, height, decoded stream, header) of every image XObject of a matplotlib PDF."""
    out = []
    for m in re.finditer(rb"/Subtype /Image(.*?)>>\s*stream\r?\n", data, re.S):
        head = m.group(1)
        w = int(re.search(rb"/Width (\d+)", head).group(1))
        h = int(re.search(rb"/Height (\d+)", head).group(1))
        assert b"/FlateDecode" in head
        out.append((w, h, zlib.decompressobj().decompress(data[m.end():]), head))
    return out


def _png_predicted(raw: bytes, w: int, h: int) -> np.ndarray:
    """Decode RGB rows stored with a PDF PNG predictor (/Predictor 10+: PNG's row filters)
    by wrapping them as the IDAT of a PNG file and letting Pillow read it."""
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    return np.asarray(Image.open(io.BytesIO(png)))


def test_pdf_embeds_an_image_with_exactly_its_pixels(tmp_path, pixels):
    data = figures.save(pixels, tmp_path / "a.pdf", dpi=72).read_bytes()
    (w, h, raw, head), = _pdf_images(data)
    assert (w, h) == (37, 23) and b"/Predictor" in head
    # matplotlib stores the rows bottom-up and draws them with a vertical flip, at 37 x 23 pt
    # (its pixel size at 72 dpi) on a page of that size: one image pixel per device pixel
    assert np.array_equal(_png_predicted(raw, w, h)[::-1], pixels)
    contents = b"".join(zlib.decompressobj().decompress(data[m.end():])
                        for m in re.finditer(rb"<< /Length \d+ 0 R /Filter /FlateDecode >>\s*stream\n", data))
    assert re.search(rb"37 0 0 -23 0 23 cm /I1 Do", contents)
    assert re.search(rb"/MediaBox \[ 0 0 37 23 \]", data)


def test_pdf_fonts_are_embedded_truetype_and_svg_text_is_text(tmp_path):
    pdf = figures.save(figures.registry()["dfa_phi1"](), tmp_path / "dfa.pdf").read_bytes()
    assert b"/FontFile2" in pdf and b"/CIDFontType2" in pdf  # Type 42: TrueType outlines embedded
    assert b"/Type3" not in pdf and b"/FontFile3" not in pdf
    svg = figures.save(figures.registry()["dfa_phi1"](), tmp_path / "dfa.svg").read_text()
    texts = re.findall(r"<text[^>]*>([^<]*)</text>", svg)
    assert "pmh &amp; psp" in texts and "true" in texts
    assert 'id="DejaVuSans-' not in svg  # no glyphs turned into paths


def test_vector_files_are_reproducible(tmp_path):
    a = figures.save(figures.registry()["dfa_phi1"](), tmp_path / "a.pdf").read_bytes()
    b = figures.save(figures.registry()["dfa_phi1"](), tmp_path / "b.pdf").read_bytes()
    assert a == b


def test_unknown_format_and_bad_dpi_are_labkit_errors(tmp_path):
    with pytest.raises(LabkitError, match="unknown figure format 'jpg'"):
        figures.render(tmp_path, ["dfa_phi1"], format="jpg")
    for dpi in (0, 10_000, 72.5, True):
        with pytest.raises(LabkitError, match="--dpi"):
            figures.check_dpi(dpi)


# ----------------------------------------------------------------------------- command line
def test_render_list_prints_name_notebook_and_caption():
    r = labkit("render", "--list")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == len(figures.registry())
    for (name, notebook, caption), line in zip(figures.listing(), lines):
        assert line.split()[:2] == [name, notebook] and line.endswith(caption)
    as_json = json.loads(labkit("render", "--list", "--json").stdout)
    assert as_json[0] == dict(zip(("name", "notebook", "caption"), figures.listing()[0]))


def test_render_svg_and_pdf_from_the_command_line(tmp_path):
    r = labkit("render", "--out", str(tmp_path), "--format", "pdf", "--dpi", "72", "sim_scene_top", "dfa_fig3")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["wrote", str(tmp_path / "sim_scene_top.pdf"), "wrote", str(tmp_path / "dfa_fig3.pdf")]
    (w, h, _, _), = _pdf_images((tmp_path / "sim_scene_top.pdf").read_bytes())
    assert (w, h) == (320, 240)  # the LABKIT_FAST camera size, unresampled
    r = labkit("render", "--out", str(tmp_path), "--format", "svg", "dfa_fig3")
    assert r.returncode == 0 and (tmp_path / "dfa_fig3.svg").read_text().count("<text") >= 27


def test_render_refuses_bad_options_cleanly(tmp_path):
    for args, message in ((["--out", str(tmp_path), "--dpi", "0"], "--dpi 0"),
                          (["dfa_phi1"], "--out DIR is required")):
        r = labkit("render", *args)
        assert r.returncode == 2 and r.stderr.startswith("labkit: error: ") and message in r.stderr
        assert "Traceback" not in r.stderr
    r = labkit("render", "--out", str(tmp_path), "--format", "gif")
    assert r.returncode == 2 and "invalid choice: 'gif'" in r.stderr


def test_show_draws_a_figure_with_its_caption_from_the_registry(monkeypatch):
    import IPython.display
    import matplotlib.pyplot as plt

    shown = []
    monkeypatch.setattr(IPython.display, "display", lambda obj, **kw: shown.append((obj, kw)))
    figures.show("dfa_phi1")
    (fig, _), (caption, kw) = shown
    assert hasattr(fig, "savefig") and not plt.fignum_exists(fig.number)  # shown once, then closed
    assert caption.data == f"*Figure `dfa_phi1`: {figures.caption('dfa_phi1')}*"
    assert kw == {"metadata": {"labkit": {"figure": "dfa_phi1"}}}
    with pytest.raises(LabkitError, match="unknown figure"):
        figures.show("no_such_figure")
