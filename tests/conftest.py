"""Test-wide settings: headless matplotlib and the shrunk runs of LABKIT_FAST; the browser fixtures."""
import importlib.util
import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("LABKIT_FAST", "1")

# The real-browser fixtures (tests/browser.py), loaded by path like the grading fixture course.
_spec = importlib.util.spec_from_file_location("labkit_test_browser", Path(__file__).with_name("browser.py"))
browser_helpers = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = browser_helpers
_spec.loader.exec_module(browser_helpers)
browser, offline_page = browser_helpers.browser, browser_helpers.offline_page
