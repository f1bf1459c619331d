"""Test-wide settings: headless matplotlib and the shrunk runs of LABKIT_FAST."""
import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("LABKIT_FAST", "1")
