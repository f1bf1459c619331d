"""A real browser for the tests: Debian's ``chromium`` driven by Playwright for Python.

Playwright's own browser download cannot be used here, so the system chromium is
launched by path. Fixtures (registered in ``tests/conftest.py``):

- ``browser``: one headless chromium per test session;
- ``offline_page``: a fresh page that may load ``file://`` URLs only; every other request
  is aborted and listed in ``page.blocked`` (a static site that needs the network shows up
  there).

Where chromium or Playwright is missing, the tests that use them are skipped with the
reason, except in CI (the ``CI`` environment variable, set by ``.ci/run``), where that
is a failure: CI installs the browser and must run these tests.
"""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

CHROMIUM = Path(os.environ.get("LABKIT_CHROMIUM", "/usr/bin/chromium"))
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def missing() -> str | None:
    """Why no browser test can run here, or None when chromium and Playwright are both installed."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install -r environment.txt)"
    if not (CHROMIUM.is_file() and os.access(CHROMIUM, os.X_OK)):
        found = shutil.which("chromium")
        hint = f" (there is one at {found}: set LABKIT_CHROMIUM)" if found else ""
        return f"no chromium at {CHROMIUM}{hint}; install it with: apt-get install -y chromium"
    return None


def require_browser() -> None:
    """Skip the calling test when no browser can run, with the reason; in CI, fail instead."""
    reason = missing()
    if reason is None:
        return
    if os.environ.get("CI"):
        pytest.fail(f"browser test in CI: {reason}", pytrace=False)
    pytest.skip(f"no real browser here: {reason}")


@pytest.fixture(scope="session")
def browser():
    """A headless chromium (Playwright ``Browser``) for the whole session."""
    require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, headless=True)
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.fixture
def offline_page(browser):
    """A page in its own context that loads ``file://`` URLs only; ``page.blocked`` lists the rest."""
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    page = context.new_page()
    page.blocked = []

    def route(r):
        if r.request.url.startswith(("file:", "data:")):
            r.continue_()
        else:
            page.blocked.append(r.request.url)
            r.abort()

    context.route("**/*", route)
    try:
        yield page
    finally:
        context.close()
