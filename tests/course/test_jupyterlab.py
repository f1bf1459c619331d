"""The released course in a real browser: the student edition's own JupyterLab (its fresh
venv, conftest.py) on 127.0.0.1 with a token, driven by headless chromium through
Playwright, as a student uses it.

- released 06 and 07, Run All from the Run menu, reach the end with no error cell, and
  every exercise's visible check says "not done yet";
- 06's sliders render as widgets, and moving one (the keyboard on its handle) redraws the figure;
- 07's task chooser, given a formula, says "executing step k of n…" with its button
  disabled meanwhile, then shows the plan and a final frame.

The browser comes from the ``browser`` fixture (tests/browser.py): where chromium or
Playwright is missing, these tests are skipped with the reason, except in CI, where that
fails. Screenshots of each stage go to the test's folder (and to ``$LABKIT_SCREENSHOTS``
when it is set).
"""
import os
import secrets
import shutil
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

NOTEBOOKS = ("06_constrained_controller.ipynb", "07_pick_and_place.ipynb")  # BROWSER_NOTEBOOKS of conftest.py
KERNEL_IDLE = """() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;
    const k = w && w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;
    return Boolean(k) && k.status === 'idle'; }"""
ALL_RAN = """() => { const p = [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')].map(e => e.textContent);
    return p.length > 0 && p.every(x => /\\[\\d+\\]/.test(x)); }"""
ERRORS = """() => { const m = window.jupyterapp.shell.currentWidget.content.model, out = [];
    for (let i = 0; i < m.cells.length; i++) { const c = m.cells.get(i);
        if (c.type === 'code') for (const o of c.outputs.toJSON()) if (o.output_type === 'error') out.push([i, o.ename, o.evalue]); }
    return out; }"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory, installed_edition):
    """JupyterLab of the student edition's own environment on 127.0.0.1, serving its
    released 06 and 07: (base URL, token, folder)."""
    edition, python, edition_env = installed_edition
    root = tmp_path_factory.mktemp("lab")
    course = root / "course"
    course.mkdir()
    for name in NOTEBOOKS:
        shutil.copy(edition / "notebooks" / name, course / name)
    settings = root / "settings" / "@jupyterlab"
    (settings / "notebook-extension").mkdir(parents=True)
    (settings / "notebook-extension" / "tracker.jupyterlab-settings").write_text('{"windowingMode": "none"}')
    (settings / "apputils-extension").mkdir()
    (settings / "apputils-extension" / "notification.jupyterlab-settings").write_text(
        '{"fetchNews": "false", "checkForUpdates": false}')
    port, token = free_port(), secrets.token_hex(16)
    env = {**edition_env, "LABKIT_FAST": "1", "JUPYTERLAB_SETTINGS_DIR": str(root / "settings"),
           "JUPYTERLAB_WORKSPACES_DIR": str(root / "workspaces"), "JUPYTER_RUNTIME_DIR": str(root / "runtime")}
    env.pop("MPLBACKEND", None)  # the kernel draws inline, as for a student
    log = (root / "server.log").open("w")
    server = subprocess.Popen(
        [str(python), "-m", "jupyterlab", "--no-browser", "--ip=127.0.0.1", f"--port={port}",
         f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={course}", "--LabApp.expose_app_in_browser=True",
         "--ServerApp.port_retries=0", *(["--allow-root"] if os.geteuid() == 0 else [])],
        cwd=course, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2).read()
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"JupyterLab did not start:\n{(root / 'server.log').read_text()[-3000:]}")
                time.sleep(0.5)
        yield base, token, course
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, 9)
        log.close()


def shoot(page_or_element, path: Path) -> None:
    page_or_element.screenshot(path=str(path))
    if os.environ.get("LABKIT_SCREENSHOTS"):
        target = Path(os.environ["LABKIT_SCREENSHOTS"])
        target.mkdir(parents=True, exist_ok=True)
        shutil.copy(path, target / path.name)


def run_all(browser, lab, name: str, shots: Path):
    """Open a released notebook in a fresh JupyterLab workspace, Run All from the Run menu and
    wait for the end; returns the page."""
    base, token, _ = lab
    page = browser.new_context(viewport={"width": 1400, "height": 1000}).new_page()
    page.goto(f"{base}/lab/workspaces/{name[:2]}/tree/{name}?token={token}&reset")
    page.wait_for_selector(".jp-Notebook .jp-CodeCell", timeout=120_000)
    page.wait_for_function(KERNEL_IDLE, timeout=120_000)
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
    page.wait_for_function(ALL_RAN, timeout=900_000, polling=500)
    page.wait_for_function(KERNEL_IDLE, timeout=120_000)
    shoot(page, shots / f"{name[:2]}_ran.png")
    return page


def assert_ran_unsolved(page, name: str):
    assert page.evaluate(ERRORS) == [], f"{name}: error cells"
    text = page.locator(".jp-Notebook").inner_text()
    ids = {"06": ["06-assemble", "06-qp"], "07": ["07-phases", "07-own-task"]}[name[:2]]
    for ex_id in ids:
        assert f"☐ {ex_id}: not done yet" in text, ex_id


def test_released_06_runs_to_the_end_and_a_moved_slider_redraws_the_figure(browser, lab, tmp_path):
    page = run_all(browser, lab, NOTEBOOKS[0], tmp_path)
    assert_ran_unsolved(page, NOTEBOOKS[0])
    cell = page.locator(".jp-CodeCell", has=page.locator(".widget-slider")).first
    cell.scroll_into_view_if_needed()
    assert cell.locator(".widget-slider").count() == 3  # eta, lambda, d_safe, as widgets
    assert [r.inner_text() for r in cell.locator(".widget-readout").all()] == ["2.00", "0.0100", "0.02"]
    image = cell.locator(".jp-OutputArea-output img").first
    before = image.get_attribute("src")
    shoot(cell, tmp_path / "06_sliders_before.png")
    cell.locator(".noUi-handle").first.focus()
    page.keyboard.press("ArrowRight")  # eta 2.0 -> 2.5
    page.wait_for_function("""(src) => { const c = [...document.querySelectorAll('.jp-CodeCell')]
        .find(c => c.querySelector('.widget-slider')); const i = c && c.querySelector('.jp-OutputArea-output img');
        return Boolean(i) && i.getAttribute('src') !== src; }""", arg=before, timeout=120_000)
    page.wait_for_function(KERNEL_IDLE, timeout=120_000)
    assert cell.locator(".widget-readout").first.inner_text() == "2.50"  # the figure above was redrawn for it
    shoot(cell, tmp_path / "06_sliders_after.png")
    page.context.close()


def test_released_07_runs_to_the_end_and_the_chooser_shows_a_plan_and_a_final_frame(browser, lab, tmp_path):
    page = run_all(browser, lab, NOTEBOOKS[1], tmp_path)
    assert_ran_unsolved(page, NOTEBOOKS[1])
    cell = page.locator(".jp-CodeCell", has=page.locator("button.widget-button")).first
    cell.scroll_into_view_if_needed()
    cell.locator(".widget-text input").first.fill("E book@book")
    page.evaluate("""() => { const c = [...document.querySelectorAll('.jp-CodeCell')].find(c => c.querySelector('button.widget-button'));
        window.__seen = []; window.__watch = setInterval(() => {
            const label = c.querySelector('.widget-vbox > .widget-label'), button = c.querySelector('button.widget-button');
            window.__seen.push([label ? label.textContent : '', button.disabled]); }, 25); }""")
    cell.locator("button.widget-button").first.click()
    page.wait_for_function("""() => { const c = [...document.querySelectorAll('.jp-CodeCell')].find(c => c.querySelector('button.widget-button'));
        const label = c.querySelector('.widget-vbox > .widget-label');
        return Boolean(label) && label.textContent.startsWith('done') && !c.querySelector('button.widget-button').disabled; }""",
                           timeout=300_000)
    seen = page.evaluate("() => { clearInterval(window.__watch); return window.__seen; }")
    said = {text for text, disabled in seen if disabled}  # what the line said while the button was disabled
    assert {"planned 5 actions; executing step 1 of 5…", "executing step 2 of 5…"} <= said, seen
    assert not any(text.startswith("executing") for text, disabled in seen if not disabled), seen
    output = cell.locator(".widget-output")
    output.scroll_into_view_if_needed()
    text = output.inner_text()
    assert "E book@book: 5 steps, success True" in text and "PLACE book at book" in text
    assert output.locator("img").count() == 1  # the final frame
    assert output.locator("img").first.evaluate("i => i.naturalWidth") >= 320
    shoot(output, tmp_path / "07_chooser.png")
    page.context.close()
