"""The fixture course of the grading tests (see course.py), loaded by path."""
import importlib.util
import sys
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location("grading_fixture_course", Path(__file__).with_name("course.py"))
course_module = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = course_module
_spec.loader.exec_module(course_module)


@pytest.fixture(scope="session")
def course():
    """The fixture-course helpers (notebooks, checks, submissions)."""
    return course_module
